"""Infrastructure below every layer (imports only the standard library and numpy).

``cache``: the byte-bounded LRU every process-wide cache uses and the map content hash its keys
start with; ``validate``: the checks of the config dataclasses; ``lifeline``: worker processes
that die with their parent; ``warmup``: once-per-process warm-ups of compiled code; ``lazy``:
imports deferred to first use (the planner registry, package entry points).
"""

from panama.utils.cache import LRUCache, content_hash, one_entry, value_nbytes
from panama.utils.validate import (
    require_batch_size,
    require_bool,
    require_in,
    require_int,
    require_number,
    require_range,
)
from panama.utils.warmup import swap_instance, warm_up

__all__ = [
    "LRUCache",
    "content_hash",
    "one_entry",
    "require_batch_size",
    "require_bool",
    "require_in",
    "require_int",
    "require_number",
    "require_range",
    "swap_instance",
    "value_nbytes",
    "warm_up",
]
