"""What a run is doing, while it does it: the phase on the run's bar, a bar per long phase.

The run's bar counts agent-steps; its description names the stage and the phase
(``stage 0 Random-32x32-2 · demonstrations``), so the minutes before the first agent-step are
not a silent ``0.00agent-step``. Each phase that takes more than a moment gets a labelled bar of
its own under it (what, how many, rate, time left): the stage's demonstrations and their
rehearsal and recovery episodes (episodes), pretraining (learning steps), each evaluation round
(episodes). Every phase and every bar is also passed to :attr:`RunProgress.hooks`, which is how
a test or a notebook sees them without a terminal; with ``logger.progress_bar=false`` the hooks
still run and no bar is drawn.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

Advance = Callable[[float], None]  # adds done work (episodes, learning steps) to a bar
# {n:.0f}: work may advance in fractions (an episode is half done when planned, done when replayed)
BAR_FORMAT = "{l_bar}{bar}| {n:.0f}/{total_fmt} {unit} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"


@dataclass(frozen=True)
class ProgressEvent:
    """One announcement: ``kind`` is ``phase`` (the run's bar now says ``label``), ``start`` or
    ``end`` (a bar of ``total`` ``unit`` labelled ``label`` opens or closes)."""

    kind: str
    label: str
    total: float | None = None
    unit: str = ""


def _noop(_: float) -> None:
    return None


class RunProgress:
    """The run's bar (agent-steps, with the stage and phase as its description) and the
    labelled bars of the phases before and between collection."""

    def __init__(self, bars: bool = True) -> None:
        self.bars = bars
        self.hooks: list[Callable[[ProgressEvent], None]] = []
        self.main: Any = None
        self.stage_label = ""
        self.phase_label = ""

    # ----------------------------------------------------------------------- the run's bar
    def start(self, total: int | None, initial: int) -> None:
        """Open the run's bar at ``initial`` agent-steps (``total`` None or 0: no total)."""
        if self.bars:
            from tqdm import tqdm

            self.main = tqdm(
                total=total or None,
                initial=initial,
                unit="agent-step",
                unit_scale=True,
                dynamic_ncols=True,
                smoothing=0.1,
                desc=self._description() or None,
            )

    def advance(self, agent_steps: int, **postfix: Any) -> None:
        if self.main is not None:
            self.main.update(agent_steps)
            self.main.set_postfix(postfix, refresh=False)

    def close(self) -> None:
        if self.main is not None:
            self.main.close()
            self.main = None

    # --------------------------------------------------------------------- what it is doing
    def stage(self, label: str) -> None:
        """The stage the run is in (``stage 2 Room-32x32-4``), shown before every phase."""
        self.stage_label = label

    def phase(self, label: str) -> None:
        """The run's bar now says ``<stage> · <label>`` (``collecting``, ``starting workers``)."""
        self.phase_label = label
        if self.main is not None:
            self.main.set_description_str(self._description())
        self._emit(ProgressEvent("phase", self._description()))

    @contextmanager
    def task(self, label: str, total: float, unit: str) -> Iterator[Advance]:
        """A labelled bar of ``total`` ``unit`` under the run's bar while the block runs; the
        run's bar names the phase meanwhile and returns to the previous one after it. Yields
        the function that adds done work (fractions allowed)."""
        previous = self.phase_label
        self.phase(label)
        title = f"{self.stage_label} · {label}" if self.stage_label else label
        self._emit(ProgressEvent("start", title, total, unit))
        bar = None
        if self.bars:
            from tqdm import tqdm

            bar = tqdm(
                total=total,
                desc=title,
                unit=unit,
                leave=False,
                dynamic_ncols=True,
                position=1 if self.main is not None else None,
                bar_format=BAR_FORMAT,
            )
        try:
            yield bar.update if bar is not None else _noop
        finally:
            if bar is not None:
                bar.close()
            self._emit(ProgressEvent("end", title, total, unit))
            self.phase(previous)

    def _description(self) -> str:
        return " · ".join(p for p in (self.stage_label, self.phase_label) if p)

    def _emit(self, event: ProgressEvent) -> None:
        for hook in self.hooks:
            hook(event)


__all__ = ["BAR_FORMAT", "Advance", "ProgressEvent", "RunProgress"]
