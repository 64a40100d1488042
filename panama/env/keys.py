"""Compatibility re-export of :mod:`panama.keys` (import that one: it needs no env or numba)."""

from panama.keys import *  # noqa: F403
from panama.keys import __all__  # noqa: F401
