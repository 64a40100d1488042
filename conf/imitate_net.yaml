# `python -m panama.imitate --config-name imitate_net`: panama_net from the scale recipe.
# The shipped panama, D-Net on in every source (the SINR channel carries the map's coverage)
# and the env's blackout cost 2 (EnvConfig.blackout_cost: the observation's waypoints follow the
# cheapest path when a step held in blackout costs 1 + 2), fine-tuned on the answers of the
# expert that plans on the same distances: PIBT+swap on them (pibt_swap_net), whose paths detour
# around blackout zones where that costs fewer steps than it saves blackout steps, times 2.
# One round (labels from resets, 15,000 steps). The shipped panama_net is that round continued
# for 4,000 more steps on the same labels (init_from=<run>/round0.pt rounds=1 updates=4000; the
# card lists both runs). `rounds=2` adds the expert's answers from where the shielded policy
# stalls (`aggregation`). Nothing here is a benchmark instance: every map is generated from
# seeds in-project.
defaults:
  - imitate
  - _self_

network: true
blackout_cost: 2
planner: pibt_swap_net
rounds: 1
updates: 15000
aggregation: [shield]
