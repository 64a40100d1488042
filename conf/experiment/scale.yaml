# @package _global_
# Beyond the paper's eight agents: the scale stages of curriculum/scale (16-128 agents on
# random, maze, warehouse, room and city maps), starting from the shipped policy (which
# graduated the six paper stages) at stage 6. Demonstrations come from LaCAM* (PIBT+swap's
# sums of costs are 1.2-1.6x LaCAM's at these densities: a ranking learned from it cannot beat
# the PIBT it is shielded with), capped per stage so the buffer keeps room for the agents' own
# data, and each stage graduates on its shielded success (the same shield as panama_cs).
defaults:
  - override /curriculum: scale

name: panama-scale
init_from: panama_v1  # the six-stage policy (shipped as `panama` until the imitation recipe)
curriculum:
  start_stage: 6
collector:
  # 8 envs x 16 steps per batch: 8k transitions at 64 agents, 16k at 128 (each about 7 KB of
  # observation before compaction), instead of the default's 16 x 16
  envs_per_worker: 8
  frames_per_batch: 128
algo:
  eps_init: 0.05  # the starting policy is trained; mostly random moves would only add noise
demos:
  planner: lacam
  time_limit_s: 0.3  # LaCAM*'s anytime budget per instance; its first plan comes in milliseconds
  episodes: 1024
  max_agent_steps: 400000
  rehearsal_episodes: 0
