"""Imitation at scale: LaCAM* labels on many generated instances, fitted by a ranking loss.

The field's strongest learned MAPF solvers are trained on planner solutions at the densities
they are run at (MAPF-GPT: LaCAM solutions with up to 64 agents) and on the planner's answers
from the states their own policy reaches (MAPF-GPT-DDG). This package does that for panama's
Q-network, whose five outputs are then a ranking of the actions (the shield's input) and the
greedy policy's choice:

- :mod:`.dataset`: per-agent labelled states, stored compactly (about 340 B each).
- :mod:`.sources`: the instance families the labels come from (map, N, horizon, count).
- :mod:`.collect`: expert labels from resets, and from where the current policy leaves an
  instance (aggregation), cached on disk by content.
- :mod:`.fit`: the supervised learner (cross-entropy on the expert's action, optional margin).
- :mod:`.run`: the rounds (labels, fit, aggregate, fit), checkpointed and resumable.
"""
