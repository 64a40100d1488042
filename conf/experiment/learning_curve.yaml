# @package _global_
# Curriculum stages 0-1 for benchmarks/learning_curve.py, tuned for a 2-core CPU where the
# learner manages ~20-50 updates/s: lr 5e-4 (design: 1e-4), epsilon annealed over 500k
# agent-steps (design: 5M) and half a sampled transition per collected one. Everything else is
# the design's. Greedy success on 100 held-out episodes every 100k agent-steps.
defaults:
  - override /logger: csv

name: learning-curve
device: cpu
optim:
  lr: 5.0e-4
algo:
  eps_anneal_agent_steps: 500000
  replay_ratio: 0.5
collector:
  start_method: fork
curriculum:
  stop_stage: 1
  eval_interval_agent_steps: 100000
  eval_episodes: 100
logger:
  progress_bar: false
  log_interval_batches: 20
