"""Linear schedules driven by counters, so a resumed run lands on exactly the same value."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LinearSchedule:
    """``start`` at step 0, ``end`` from step ``steps`` on, linear in between."""

    start: float
    end: float
    steps: int

    def __call__(self, step: int) -> float:
        frac = min(max(step, 0) / max(self.steps, 1), 1.0)
        return self.start + frac * (self.end - self.start)
