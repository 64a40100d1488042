# @package _global_
# The POGEMA benchmark (python -m panama.evaluate benchmark=pogema): the shipped policy, raw
# (greedy and sampled) and shielded, beside the project's LaCAM* and PIBT+swap, on every suite at its own horizon, joined
# with the published MAPF-GPT / SCRIMP / EPH / DCC / LaCAM results. Narrow it with
# benchmark.suites=[random,warehouse] benchmark.agents=[32,64] benchmark.limit=8.
benchmark:
  name: pogema
  suites: [random, mazes, warehouse, movingai]
  agents: []
  limit: null
  root: ../shared/pogema-benchmark
policies: [panama, panama_sample, panama_cs, lacam, pibt_swap]
# LaCAM*'s anytime budget per instance: with 1 s it finds the published LaCAM's costs on these
# instances (docs/benchmark.md); the evaluation default (10 s) would make the full run 10x longer.
time_limit_s: 1.0
# The benchmark is network-off (as published); SINR along the paths is not needed.
link_metrics: false
