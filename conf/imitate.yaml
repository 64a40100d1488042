# `python -m panama.imitate`: the scale recipe. Defaults live in
# panama.training.imitation.run.ImitationConfig (the `imitate_schema` structured config).
# Labels: LaCAM* (0.2 s anytime budget) on generated instances of every map family at the
# densities of real use, MovingAI-style starts and goals; then rounds that add LaCAM*'s answers
# from where the shielded policy (round 1) and the raw one (round 2) stall. Nothing here is a
# benchmark instance: every map is generated from seeds in-project.
defaults:
  - imitate_schema
  - _self_

init_from: panama
planner: lacam
time_limit_s: 0.2
rounds: 3
updates: 30000
# round 1 from the shielded policy's states, round 2 from the raw (greedy) one's; `sample` (the
# raw policy drawing its actions, as panama_sample runs) measured no gain as a fourth round
# (docs/experiments/2026-12-21-raw-sampling.md)
aggregation: [shield, raw]
sample_temperature: 1.5
eval_episodes: 24
sources:
  - {map: random-20-20-20, num_agents: 16, episodes: 256, aggregate_episodes: 64}
  - {map: random-20-20-10, num_agents: 32, episodes: 256, aggregate_episodes: 96}
  - {map: random-20-20-20, num_agents: 32, episodes: 256, aggregate_episodes: 96}
  - {map: random-20-20-20, num_agents: 64, episodes: 192, aggregate_episodes: 96}
  - {map: maze-20-20-1-100, num_agents: 16, episodes: 192, aggregate_episodes: 96}
  - {map: maze-20-20-2, num_agents: 32, episodes: 192, aggregate_episodes: 96}
  - {map: maze-20-20-2, num_agents: 48, episodes: 128, aggregate_episodes: 64}
  - {map: warehouse-5-8-4-6-2-m, num_agents: 64, episodes: 128, aggregate_episodes: 64}
  - {map: warehouse-5-8-4-6-2-m, num_agents: 128, episodes: 64, aggregate_episodes: 32}
  - {map: room-32-32-4, num_agents: 64, max_steps: 256, episodes: 128, aggregate_episodes: 48}
  - {map: city-64-64, num_agents: 128, max_steps: 256, episodes: 48, aggregate_episodes: 24}
  - {map: city-64-64, num_agents: 256, max_steps: 256, episodes: 24, aggregate_episodes: 12}

hydra:
  run:
    dir: outputs/imitate/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/imitate/${now:%Y-%m-%d}/${now:%H-%M-%S}
