# Top-level training config. Defaults live in typed dataclasses (panama.training.config);
# this file only selects config groups and overrides values.
defaults:
  - _self_

seed: 0
device: auto
