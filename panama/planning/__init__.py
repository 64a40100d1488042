"""D-Factory's shortest paths: batched BFS distance fields, planned paths, reference A*."""

from panama.planning.astar import astar
from panama.planning.bfs import UNREACHABLE
from panama.planning.distance import FIELD_CACHE, FieldCache, distance_fields, next_cells

__all__ = ["FIELD_CACHE", "UNREACHABLE", "FieldCache", "astar", "distance_fields", "next_cells"]
