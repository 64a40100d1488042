# `python -m panama.imitate --config-name imitate_cost_to_go`: the scale recipe (imitate.yaml)
# on the observation with the cost-to-go channel (EnvConfig.cost_to_go: every visible cell's
# distance to the agent's own goal), so a fresh network (the channel changes its input), and
# its aggregation round from where the raw policy, drawing its actions, stalls.
defaults:
  - imitate
  - _self_

init_from: null
env:
  cost_to_go: true
rounds: 2
updates: 20000
aggregation: [sample]
