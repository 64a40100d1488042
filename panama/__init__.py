"""panama: network-aware multi-agent reinforcement learning for multi-agent path finding.

The package is layered so dependencies point one way (``tests/test_imports.py`` checks it):
utils -> keys -> maps -> data -> planning -> wireless -> viz -> mapf -> env -> models ->
pretrained -> training -> deploy -> evaluation -> integrations, with the command entry points
(``python -m panama.train``, ``evaluate``, ``imitate``, ``export``) above them all.
The classical MAPF planners and the solution checker (``mapf``) need only maps and planning;
training (demonstrations) and evaluation (baselines) use them.
Importing ``panama`` itself stays cheap; import the sub-package you need.
"""

__version__ = "0.1.0"
