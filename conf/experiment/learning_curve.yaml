# @package _global_
# Curriculum stages 0-1 with the design's hyperparameters, for benchmarks/learning_curve.py:
# greedy success on held-out seeds every 100k agent-steps, CSV logs, no progress bar.
defaults:
  - override /logger: csv

name: learning-curve
device: cpu
collector:
  start_method: fork
curriculum:
  stop_stage: 1
  eval_interval_agent_steps: 100000
  eval_episodes: 100
logger:
  progress_bar: false
  log_interval_batches: 20
