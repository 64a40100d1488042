"""Classical multi-agent path finding: PIBT, PIBT+swap, LaCAM* (with its LNS refiner), independent
shortest paths, the planner registry, the independent solution checker and the paths file.

Depends only on ``maps`` and ``planning`` (never on ``env``, ``training`` or ``evaluation``):
the training's demonstrations replay these planners' plans, and the evaluation compares the
learned policy against them.

Planners are found by name through the registry, the one list of them (``get_planner("lacam")``,
``available_planners()``); a planner's own options live beside it (``panama.mapf.lacam``,
``panama.mapf.refine.RefineConfig``). Importing this package is cheap: the registry imports a
numba-backed planner only when it is first asked for.
"""

from __future__ import annotations

# Each submodule's __all__ is the one list of its public names; the package re-exports them all.
from panama.mapf import checker, registry, solutions, types
from panama.mapf.checker import *  # noqa: F403
from panama.mapf.registry import *  # noqa: F403
from panama.mapf.solutions import *  # noqa: F403
from panama.mapf.types import *  # noqa: F403

__all__ = [*types.__all__, *checker.__all__, *registry.__all__, *solutions.__all__]
