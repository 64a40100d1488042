"""The paths file: every solution of a run in one compressed ``.npz``, reloadable and re-checkable.

Format (``paths.npz``, written by :func:`save_paths`):

- ``index``: a 0-d string array holding JSON, a list with one object per solution:
  ``{"id": i, "map": ..., "map_source": ..., "map_seed": ..., "map_hash": ..., "scenario": ...,
  "agents": N, "policy": ..., "network": bool, "seed": s, "solved": bool, "valid": bool,
  "instance": "<scenario>/n<N>"}``; ``id`` is the row's position in ``results.csv``.
- ``paths_<i>``: (T+1, N, 2) int16/int32 (row, col), t = 0 is the start configuration.
- ``starts_<i>``, ``goals_<i>``: (N, 2) int (row, col).

``load_paths(file)`` returns :class:`~panama.mapf.types.SavedSolution` objects;
``recheck(solution)`` rebuilds the map from ``map_source``/``map_seed`` (checking ``map_hash``)
and runs ``validate_solution`` again.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from panama.mapf.checker import validate_solution
from panama.mapf.types import SavedSolution, ValidationReport


def _compact(paths: np.ndarray) -> np.ndarray:
    small = paths.size == 0 or int(np.abs(paths).max()) < np.iinfo(np.int16).max
    return paths.astype(np.int16 if small else np.int32)


def save_paths(file: str | Path, solutions: list[SavedSolution]) -> Path:
    """Write ``solutions`` to ``file`` (``.npz``, compressed); returns the path."""
    file = Path(file)
    arrays: dict[str, np.ndarray] = {}
    index = []
    for i, sol in enumerate(solutions):
        index.append({**sol.meta, "id": int(sol.meta.get("id", i))})
        arrays[f"paths_{i}"] = _compact(np.asarray(sol.paths))
        arrays[f"starts_{i}"] = _compact(np.asarray(sol.starts))
        arrays[f"goals_{i}"] = _compact(np.asarray(sol.goals))
    arrays["index"] = np.array(json.dumps(index))
    file.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(file, **arrays)  # type: ignore[arg-type]
    return file


def load_paths(file: str | Path) -> list[SavedSolution]:
    """Every solution stored in a ``paths.npz`` (arrays as int64), in row order."""
    with np.load(Path(file), allow_pickle=False) as data:
        index = json.loads(str(data["index"]))
        return [
            SavedSolution(
                meta,
                data[f"paths_{k}"].astype(np.int64),
                data[f"starts_{k}"].astype(np.int64),
                data[f"goals_{k}"].astype(np.int64),
            )
            for k, meta in enumerate(index)
        ]


def recheck(solution: SavedSolution) -> ValidationReport:
    """Validate a stored solution again against its (rebuilt) map."""
    return validate_solution(solution.grid(), solution.starts, solution.goals, solution.paths)


__all__ = ["load_paths", "recheck", "save_paths"]
