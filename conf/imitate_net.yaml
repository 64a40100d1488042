# `python -m panama.imitate --config-name imitate_net`: panama_net from the scale recipe.
# The shipped panama, D-Net on in every source (the SINR channel carries the map's coverage),
# fine-tuned on the answers of a network-aware expert: PIBT+swap whose distances charge a step
# in blackout 1 + 2 (pibt_swap_net, panama.planning.coverage), so its paths detour around
# blackout zones where that costs fewer steps than it saves blackout steps, times 2. Round 1
# adds the expert's answers from where the shielded policy stalls. Nothing here is a benchmark
# instance: every map is generated from seeds in-project.
defaults:
  - imitate
  - _self_

network: true
planner: pibt_swap_net
rounds: 2
updates: 15000
aggregation: [shield]
