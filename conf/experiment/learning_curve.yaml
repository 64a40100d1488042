# @package _global_
# Curriculum stages 0-1 with the default configuration for benchmarks/learning_curve.py: CSV logs,
# greedy evaluation (stage and held-out) every 100k agent-steps, fork-started workers.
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
