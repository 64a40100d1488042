# `python -m panama.imitate --config-name imitate_net`: panama_net from the scale recipe.
# The shipped panama, D-Net on in every source (the SINR channel carries the map's coverage)
# and the env's blackout cost 2 (EnvConfig.blackout_cost: the observation's waypoints follow the
# cheapest path when a step held in blackout costs 1 + 2), fine-tuned on the answers of the
# expert that plans on the same distances: PIBT+swap on them (pibt_swap_net), whose paths detour
# around blackout zones where that costs fewer steps than it saves blackout steps, times 2.
# One round (labels from resets, 15,000 steps): the shipped panama_net is that round (the run
# that made it was set for a second, aggregating round and stopped before it finished: on 2
# cores beside the evaluations it would have taken another 40 minutes). `rounds=2` adds the
# expert's answers from where the shielded policy stalls. Nothing here is a benchmark
# instance: every map is generated from seeds in-project.
defaults:
  - imitate
  - _self_

network: true
blackout_cost: 2
planner: pibt_swap_net
rounds: 1
updates: 15000
aggregation: [shield]
