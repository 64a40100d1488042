# `python -m panama.imitate --config-name imitate_net_cs`: panama_net distilled from the shielded
# panama with the coverage cost. Same sources, network and env blackout cost as imitate_net (the
# student sees the SINR channel and waypoints on the coverage-weighted distances), but the expert
# is `panama` through CS-PIBT with blackout cost 2 (planner panama_cs_c2, policy_expert.py): the
# detours pibt_swap_net takes, at the makespan of panama's LaCAM*-imitated ranking instead of
# PIBT's (measured in docs/experiments/2026-12-24-tradeoff-page.md). Nothing here is a benchmark
# instance: every map is generated from seeds in-project.
defaults:
  - imitate_net
  - _self_

planner: panama_cs_c2
