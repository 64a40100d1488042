# The design's six stages, easiest first; graduate when greedy success >= threshold (Gamma_c).
stages:
  - {name: Random-32x32-2, map: random-32-32-10, num_agents: 2, max_steps: 200}
  - {name: Random-32x32-4, map: random-32-32-10, num_agents: 4, max_steps: 200}
  - {name: Room-32x32-4, map: room-32-32-4, num_agents: 4, max_steps: 300}
  - {name: Room-32x32-6, map: room-32-32-4, num_agents: 6, max_steps: 300}
  - {name: Room-32x32-8, map: room-32-32-4, num_agents: 8, max_steps: 300}
  - {name: Warehouse-161x63-8, map: warehouse-10-20-10-2-1, num_agents: 8, max_steps: 1000}
threshold: 0.9
start_stage: 0
stop_stage: -1
