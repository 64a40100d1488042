"""An evaluation's results on disk as they finish, so none is lost and a new run can continue.

Layout under the run dir::

    partial/results.csv        ResultRow columns + ``job``: one row per instance, appended and
                               flushed to disk as each job finishes (completion order)
    partial/paths/<job>.npz    that job's solutions (``panama.mapf.solutions`` format), written
                               before its rows: a row on disk always has its paths

``job`` is a digest of what makes the job's result (policy, settings, instances; see
``panama.evaluation.runner.job_digest``), not its position, so ``resume=<dir>`` with the same
or a larger config skips exactly the jobs that finished. A job counts as finished when its rows
and its paths file agree; the row a kill cut in half is dropped (and its job runs again). Jobs
that ended with a dead worker are not journaled: a resumed run retries them.
"""

from __future__ import annotations

import csv
import os
import shutil
from collections.abc import Sequence
from pathlib import Path

from panama.evaluation.reports import row_from_record, row_record
from panama.evaluation.types import ResultRow
from panama.mapf.solutions import load_paths, save_paths
from panama.mapf.types import SavedSolution

PARTIAL = "partial"
JOB_COLUMN = "job"

Finished = dict[str, tuple[list[ResultRow], list[SavedSolution]]]  # job digest -> results


class Journal:
    """The ``partial/`` folder of one evaluation run dir."""

    def __init__(self, run_dir: str | Path) -> None:
        self.dir = Path(run_dir) / PARTIAL
        self.csv = self.dir / "results.csv"
        self.paths = self.dir / "paths"

    @property
    def exists(self) -> bool:
        return self.csv.is_file()

    def start(self, *, keep: bool = False) -> None:
        """Open for appending: ``keep`` continues what is there (a torn last line is cut off),
        else the journal starts empty."""
        if not keep and self.dir.exists():
            shutil.rmtree(self.dir)
        self.paths.mkdir(parents=True, exist_ok=True)
        if keep and self.exists:
            _cut_torn_line(self.csv)
        if not self.exists:
            with open(self.csv, "w", newline="") as fh:
                csv.writer(fh).writerow([*ResultRow.columns(), JOB_COLUMN])

    def record(
        self, digest: str, rows: Sequence[ResultRow], solutions: Sequence[SavedSolution]
    ) -> None:
        """Append one finished job: its paths file first, then its rows, flushed to disk."""
        save_paths(self.paths / f"{digest}.npz", list(solutions))
        with open(self.csv, "a", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=[*ResultRow.columns(), JOB_COLUMN])
            for row in rows:
                writer.writerow(row_record(row) | {JOB_COLUMN: digest})
            fh.flush()
            os.fsync(fh.fileno())

    def finished(self) -> Finished:
        """Every job whose rows and paths file are both complete."""
        if not self.exists:
            return {}
        rows: dict[str, list[ResultRow]] = {}
        with open(self.csv, newline="") as fh:
            for rec in csv.DictReader(fh):
                digest = rec.pop(JOB_COLUMN, None)
                try:
                    row = row_from_record(rec)
                except (TypeError, ValueError):  # the line a kill cut short
                    continue
                if digest:
                    rows.setdefault(digest, []).append(row)
        out: Finished = {}
        for digest, job_rows in rows.items():
            file = self.paths / f"{digest}.npz"
            try:
                sols = load_paths(file)
            except (OSError, ValueError, KeyError):
                continue
            if len(sols) == len(job_rows):
                out[digest] = (job_rows, sols)
        return out


def _cut_torn_line(file: Path) -> None:
    """Drop a last line without its newline (a write cut short by a kill)."""
    data = file.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(file, "r+b") as fh:
            fh.truncate(data.rfind(b"\n") + 1)


__all__ = ["JOB_COLUMN", "PARTIAL", "Finished", "Journal"]
