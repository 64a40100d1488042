# hydra-ray-launcher on a private single-node Ray cluster started for the sweep:
# `python -m panama.train -m hydra/launcher=ray_local seed=0,1,2`. Ray swaps 127.0.0.1 for this
# machine's address unless RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 is in the environment (then the
# cluster is reachable from this machine only; the tests run it so).
# On a cluster use the plugin's own option instead: hydra/launcher=ray
# hydra.launcher.ray.init.address=auto (docs/scaling.md).
defaults:
  - ray

ray:
  init:
    address: local
    num_cpus: null  # this machine's CPUs
    include_dashboard: false
    _node_ip_address: 127.0.0.1
  remote:
    num_cpus: 1  # CPUs each job reserves; raise it for jobs with collector workers
