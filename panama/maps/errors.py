"""One error type for every malformed map or scenario input."""

from __future__ import annotations

from pathlib import Path


class MapFormatError(ValueError):
    """A map or scenario file is malformed.

    The message always names the source, the 1-based line and what was expected, so users can
    fix the file without reading the parser.
    """

    def __init__(self, source: str | Path, line: int | None, message: str) -> None:
        where = f"{source}:{line}" if line is not None else f"{source}"
        super().__init__(f"{where}: {message}")
        self.source = str(source)
        self.line = line
