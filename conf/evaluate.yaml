# `python -m panama.evaluate`: defaults live in panama.evaluation.config.EvalConfig (registered
# as the `evaluate_schema` structured config); this file only selects it and overrides values.
# Examples:
#   python -m panama.evaluate policies=[lacam,pibt] scenarios=../shared/movingai/scen agents=[8,16,32]
#   python -m panama.evaluate policy=random instances.family=room-32-32-4 instances.count=25
#   python -m panama.evaluate benchmark=pogema benchmark.suites=[random] benchmark.limit=4
defaults:
  - evaluate_schema
  - benchmark: null   # benchmark=pogema: the POGEMA benchmark's suites (conf/benchmark/pogema.yaml)
  - _self_

hydra:
  run:
    dir: outputs/evaluate/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/evaluate/${now:%Y-%m-%d}/${now:%H-%M-%S}
