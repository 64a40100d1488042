"""The network trade-off of one policy against another, read on the runs both solved.

"Halves the blackout agent-steps for at most 10 % more makespan" compares two policies on the
same instances: means over each policy's own solved runs would mix instances (the one that
solves the harder instances looks worse). :func:`paired_tradeoff` pairs the rows of the two
policies by (instance, seed) within one (map, N) group, keeps the pairs both solved, and
returns the ratios of the sums, next to the blackout lower bound of the same instances when one
is given (:func:`instance_bounds`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from panama.evaluation.blackout_bound import blackout_lower_bound
from panama.evaluation.instances import Instance
from panama.evaluation.links import kappa_db, sinr_db_map
from panama.evaluation.types import ResultRow


@dataclass(frozen=True)
class Tradeoff:
    """``candidate`` against ``reference`` on ``pairs`` runs both solved (sums over the pairs)."""

    map: str
    agents: int
    pairs: int
    blackout_reference: float
    blackout_candidate: float
    makespan_reference: float
    makespan_candidate: float
    blackout_bound: float  # NaN when no bound was given for these instances

    @property
    def blackout_ratio(self) -> float:
        """candidate / reference blackout agent-steps (0.5 = halved); NaN without pairs."""
        return _ratio(self.blackout_candidate, self.blackout_reference)

    @property
    def makespan_ratio(self) -> float:
        """candidate / reference makespan (1.1 = 10 % longer); NaN without pairs."""
        return _ratio(self.makespan_candidate, self.makespan_reference)

    @property
    def avoidable_cut(self) -> float:
        """Share of the reference's avoidable blackouts (above the bound) the candidate removed."""
        avoidable = self.blackout_reference - self.blackout_bound
        return _ratio(self.blackout_reference - self.blackout_candidate, avoidable)


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 and not math.isnan(a) else math.nan


def paired_tradeoff(
    rows: Sequence[ResultRow],
    reference: str,
    candidate: str,
    map_name: str,
    agents: int,
    bound: Mapping[str, float] | None = None,
) -> Tradeoff:
    """``candidate`` against ``reference`` on ``map_name`` with ``agents`` agents.

    ``bound`` maps an instance name to its blackout lower bound
    (:func:`panama.evaluation.blackout_bound.blackout_lower_bound` summed over agents); it is
    summed over the instances of the pairs.
    """
    def solved(policy: str) -> dict[tuple[str, int], ResultRow]:
        return {(r.instance, r.seed): r for r in rows
                if r.policy == policy and r.map == map_name and r.agents == agents and r.solved}

    ref, cand = solved(reference), solved(candidate)
    keys = sorted(ref.keys() & cand.keys())
    bounds = [bound[k[0]] for k in keys if bound is not None and k[0] in bound]
    return Tradeoff(
        map=map_name,
        agents=agents,
        pairs=len(keys),
        blackout_reference=sum(ref[k].blackout_steps for k in keys),
        blackout_candidate=sum(cand[k].blackout_steps for k in keys),
        makespan_reference=sum(ref[k].makespan for k in keys),
        makespan_candidate=sum(cand[k].makespan for k in keys),
        blackout_bound=sum(bounds) if keys and len(bounds) == len(keys) else math.nan,
    )


def instance_bounds(
    instances: Sequence[Instance], wireless_seed: int = 0
) -> dict[str, tuple[str, int, float]]:
    """Instance key -> (map, N, blackout lower bound summed over agents) with D-Net's map for
    ``wireless_seed``; maps D-Net cannot deploy on are left out."""
    bounds: dict[str, tuple[str, int, float]] = {}
    for inst in instances:
        grid = inst.grid()
        db = sinr_db_map(grid, wireless_seed)
        if db is None:
            continue
        dark = np.nan_to_num(db, nan=np.inf) < kappa_db()
        lb = blackout_lower_bound(grid.free, dark, inst.starts, inst.goals).sum()
        bounds[inst.key] = (inst.map_name, inst.num_agents, float(lb))
    return bounds


__all__ = ["Tradeoff", "instance_bounds", "paired_tradeoff"]
