"""D-Factory's maps: the grid type, MovingAI and ASCII formats, seeded generators, instances."""

from panama.maps.ascii import parse_ascii
from panama.maps.components import component_labels, largest_component
from panama.maps.errors import MapFormatError
from panama.maps.generators import empty_map, maze_map, random_map, room_map, warehouse_map
from panama.maps.grid import ACTION_DELTAS, ACTION_NAMES, GridMap, as_blocked
from panama.maps.instances import first_duplicate, sample_instance
from panama.maps.movingai import (
    Scenario,
    find_map_for,
    load_map,
    load_scenario,
    parse_map_text,
    parse_scenario_text,
    save_map,
    save_scenario,
)
from panama.maps.registry import MAP_FAMILIES, cached_map, make_map

__all__ = [
    "ACTION_DELTAS",
    "ACTION_NAMES",
    "MAP_FAMILIES",
    "GridMap",
    "MapFormatError",
    "Scenario",
    "as_blocked",
    "cached_map",
    "component_labels",
    "empty_map",
    "find_map_for",
    "first_duplicate",
    "largest_component",
    "load_map",
    "load_scenario",
    "make_map",
    "maze_map",
    "parse_ascii",
    "parse_map_text",
    "parse_scenario_text",
    "random_map",
    "room_map",
    "sample_instance",
    "save_map",
    "save_scenario",
    "warehouse_map",
]
