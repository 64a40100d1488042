seed: 0
device: auto
threads: 0
total_agent_steps: 0
resume: /work/runs/netft-3/last.pt
resume_allow_changes:
- curriculum.advance_on_budget
- curriculum.max_stage_agent_steps
init_from: panama
name: panama-network-finetune
env:
  map: random-32-32-10
  num_agents: 8
  max_steps: 200
  fov_radius: 7
  waypoints: 5
  comm_steps: 5
  comm_range_factor: 2.0
  swap_fraction: 1.0
  uniform_fraction: 0.5
  map_pool_size: 8
  scenario: null
  starts: null
  goals: null
  network: true
  wireless: {}
  reward:
    goal: 2.0
    time: -0.01
    collision: -1.0
    pbrs_beta: 0.23
    gamma: 0.99
    path_conflict: -1.0
    network: -0.1
    network_on_goal: false
  seed: 0
  field_cache_mb: 512
model:
  name: dual_stream
  conv_channels:
  - 16
  - 32
  - 32
  conv_strides:
  - 1
  - 2
  - 2
  vector_hidden:
  - 64
  - 64
  head_hidden:
  - 256
  activation: relu
  vector_signs: true
  num_actions: 5
algo:
  gamma: 0.99
  double_dqn: true
  loss_function: smooth_l1
  tau: 0.005
  n_step: 3
  batch_size: 256
  precision: auto
  replay_ratio: 1.0
  warmup_transitions: 10000
  eps_init: 0.05
  eps_end: 0.01
  eps_anneal_agent_steps: 2000000
  advantage_alpha: 0.0
optim:
  name: adamw
  lr: 0.0001
  lr_scaling: sqrt
  reference_batch: 64
  weight_decay: 0.01
  max_grad_norm: 1.0
buffer:
  capacity: 2000000
  alpha: 0.6
  beta_init: 0.4
  beta_end: 1.0
  beta_anneal_updates: 200000
  priority_eps: 1.0e-06
  storage: memory
  scratch_dir: ''
  compact: true
  vector_dtype: float16
collector:
  kind: async
  num_workers: 2
  envs_per_worker: 16
  frames_per_batch: 256
  weight_sync_interval: 1
  worker_threads: 1
  start_method: spawn
  ray_cpus_per_worker: 1.0
curriculum:
  stages:
  - name: Random-32x32-2
    map: random-32-32-10
    num_agents: 2
    max_steps: 200
  - name: Random-32x32-4
    map: random-32-32-10
    num_agents: 4
    max_steps: 200
  - name: Room-32x32-4
    map: room-32-32-4
    num_agents: 4
    max_steps: 300
  - name: Room-32x32-6
    map: room-32-32-4
    num_agents: 6
    max_steps: 300
  - name: Room-32x32-8
    map: room-32-32-4
    num_agents: 8
    max_steps: 300
  - name: Warehouse-161x63-8
    map: warehouse-10-20-10-2-1
    num_agents: 8
    max_steps: 1000
  start_stage: 0
  stop_stage: -1
  threshold: 0.9
  eval_interval_agent_steps: 200000
  eval_episodes: 100
  eval_seed: 1000003
  heldout_episodes: 100
  heldout_seed: 2000003
  max_stage_agent_steps: 4000000
  advance_on_budget: true
demos:
  enabled: true
  planner: auto
  episodes: 1024
  time_limit_s: 0.2
  seed: 7
  margin: 0.8
  margin_weight: 1.0
  priority_bonus: 1.0
  pretrain_updates: 3000
  recovery_episodes: 0
  recovery_updates: 1000
  rehearsal_episodes: 256
logger:
  backends:
  - csv
  - wandb
  project: panama
  wandb_mode: offline
  log_interval_batches: 10
  episode_window: 100
  progress_bar: true
checkpoint:
  interval_agent_steps: 1000000
  interval_minutes: 10.0
ray:
  address: local
  num_cpus: null
  namespace: panama
  log_to_driver: false
