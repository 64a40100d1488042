# @package _global_
# End-to-end smoke run (tests): a tiny map, 2 fork-started workers, ~1k agent-steps, < 1 min.
defaults:
  - override /model: small
  - override /curriculum: smoke
  - override /logger: csv
  - override /collector: async

name: smoke
total_agent_steps: 1024
device: cpu
collector:
  num_workers: 2
  envs_per_worker: 4
  frames_per_batch: 64
  start_method: fork
algo:
  batch_size: 32
  warmup_transitions: 128
  eps_anneal_agent_steps: 1024
buffer:
  capacity: 4096
  beta_anneal_updates: 64
demos:
  episodes: 8
  pretrain_updates: 16
  recovery_episodes: 4
  recovery_updates: 8
curriculum:
  stop_stage: 0
logger:
  log_interval_batches: 2
  progress_bar: false
checkpoint:
  interval_agent_steps: 512
