# @package _global_
# The design's exact configuration: its rewards (the env defaults), TD(0), no demonstrations,
# batch 64 in fp32 at lr 1e-4, epsilon 1.0 -> 0.1 over 5M agent-steps, one sampled transition per
# collected one, training episodes with planted head-on pairs only, to compare with the defaults
# (docs/training.md, "The defaults and the design").
defaults:
  - override /demos: disabled

name: paper
env:
  uniform_fraction: 0.0
algo:
  n_step: 1
  batch_size: 64
  precision: fp32
  replay_ratio: 1.0
  eps_init: 1.0
  eps_end: 0.1
  eps_anneal_agent_steps: 5000000
  advantage_alpha: 0.0
optim:
  lr: 1.0e-4
  lr_scaling: none
