# hydra-ray-launcher on a private single-node Ray cluster started for the sweep, listening on
# 127.0.0.1 only: `python -m panama.train -m hydra/launcher=ray_local seed=0,1,2`.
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
