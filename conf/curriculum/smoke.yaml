# Two tiny stages for tests and quick checks.
stages:
  - {name: Empty-8x8-1, map: empty-8-8, num_agents: 1, max_steps: 24}
  - {name: Random-8x8-2, map: random-8-8-10, num_agents: 2, max_steps: 32}
threshold: 0.9
eval_interval_agent_steps: 512
eval_episodes: 16
heldout_episodes: 16
max_stage_agent_steps: 0
