# @package _global_
# Curriculum stages 0-1 for benchmarks/learning_curve.py, tuned for a 2-core CPU where the
# learner manages ~20-50 updates/s: lr 5e-4 (design: 1e-4), epsilon annealed over 500k
# agent-steps (design: 5M), half a sampled transition per collected one, and a time penalty of
# -0.1 per step (design: -0.01). PBRS leaves the unshaped task's action gaps unchanged, and with
# -0.01 the gap between "toward the goal" and "stay" (~0.02-0.06) is below the Q-network's error:
# greedy play collapses into standing still (docs/training.md). With -0.1 it does not: stage 0
# graduated after 6.6 min in one run and reached 0.81 within 7 min in another. Everything else
# is the design's. Greedy success on 100 held-out episodes every 100k agent-steps.
defaults:
  - override /logger: csv

name: learning-curve
device: cpu
optim:
  lr: 5.0e-4
env:
  reward:
    time: -0.1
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
