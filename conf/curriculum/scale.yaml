# The paper's six stages (0-5, as in curriculum/default), then the scale stages (6-13): the
# densities the field's benchmarks and real fleets run at, 16 to 128 agents on small and
# medium maps of every family, generated from seeds (random, mazes, a small warehouse, rooms,
# city-like street grids). The mazes: 1-wide corridors with every dead end opened into a loop
# at 16 agents, 2-wide corridors at 32 (in 1-wide tree mazes of 20x20 LaCAM* solved 0 of 6
# instances with 32 agents within 128 steps, so there are no demonstrations to learn from). Each scale stage runs 128 steps (256 on the 64x64 city maps),
# the horizon those benchmarks give. experiment=scale starts at stage 6 from the shipped policy.
stages:
  - {name: Random-32x32-2, map: random-32-32-10, num_agents: 2, max_steps: 200}
  - {name: Random-32x32-4, map: random-32-32-10, num_agents: 4, max_steps: 200}
  - {name: Room-32x32-4, map: room-32-32-4, num_agents: 4, max_steps: 300}
  - {name: Room-32x32-6, map: room-32-32-4, num_agents: 6, max_steps: 300}
  - {name: Room-32x32-8, map: room-32-32-4, num_agents: 8, max_steps: 300}
  - {name: Warehouse-161x63-8, map: warehouse-10-20-10-2-1, num_agents: 8, max_steps: 1000}
  - {name: Random-20x20-16, map: random-20-20-20, num_agents: 16, max_steps: 128}
  - {name: Maze-20x20-16, map: maze-20-20-1-100, num_agents: 16, max_steps: 128}
  - {name: Random-20x20-32, map: random-20-20-20, num_agents: 32, max_steps: 128}
  - {name: Maze-20x20-32, map: maze-20-20-2, num_agents: 32, max_steps: 128}
  - {name: Warehouse-29x37-64, map: warehouse-5-8-4-6-2-m, num_agents: 64, max_steps: 128}
  - {name: Random-20x20-64, map: random-20-20-20, num_agents: 64, max_steps: 128}
  - {name: Room-32x32-64, map: room-32-32-4, num_agents: 64, max_steps: 256}
  - {name: City-64x64-128, map: city-64-64, num_agents: 128, max_steps: 256}
threshold: 0.9
start_stage: 0
stop_stage: -1
# at tens of agents the shielded policy is what runs: graduate on it (raw success is logged)
eval_shield: true
# 64 episodes per evaluation (+64 held-out): a success rate's standard error <= 0.063, and an
# evaluation round of a 64-agent stage stays under a minute on two cores
eval_episodes: 64
heldout_episodes: 64
eval_interval_agent_steps: 500000
max_stage_agent_steps: 4000000
advance_on_budget: true
