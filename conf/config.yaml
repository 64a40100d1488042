# Top-level training config. Defaults live in typed dataclasses (panama.training.config.TrainConfig,
# registered as "train_schema" by panama/train.py); this file only selects group options and
# overrides values. Presets (conf/experiment, docs/training.md): experiment=smoke | paper |
# learning_curve | network | network_paper | network_finetune | scale.
defaults:
  - train_schema
  - env: default
  - model: dual_stream
  - algo: ddqn
  - optim: adamw
  - buffer: prioritized
  - collector: async
  - curriculum: default
  - demos: dqfd
  - logger: default
  - _self_
  - experiment: null

env:
  reward:
    gamma: ${algo.gamma}  # PBRS must use the learner's discount
