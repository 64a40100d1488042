"""Copy the record of a training run into the repo: config, events, evaluations, no weights.

    python benchmarks/keep_run.py outputs/2026-12-15/01-32-00 docs/runs/2026-12-15-curriculum

Kept: ``config.yaml``, ``git_revision.txt``, ``events.jsonl``, the ``eval/`` and ``pretrain/``
CSV scalars and ``train/updates`` (what ``learning_curve.py --run-dir`` and
``panama.training.run_summary`` read to print the run's per-stage table and plot). Never a
checkpoint (``last.pt``, ``stage<k>.pt``: 0.7-2.7 MB each) or the replay buffer: the policies
users load are shipped in ``panama/pretrained/`` (``python -m panama.training.ship``), and
the recorded config reproduces the run (README, "Reproducing a shipped policy").
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

RECORD_FILES = ("config.yaml", "git_revision.txt", "events.jsonl")
SCALAR_GROUPS = ("eval", "pretrain")  # whole groups; of ``train/`` only ``updates.csv``


def keep(run: Path, dest: Path) -> list[Path]:
    """Copy the record of ``run`` into ``dest``; returns the files written."""
    dest.mkdir(parents=True, exist_ok=True)
    written = []
    for name in RECORD_FILES:
        if (run / name).is_file():
            shutil.copy2(run / name, dest / name)
            written.append(dest / name)
    for group in SCALAR_GROUPS:
        src = run / "csv" / "scalars" / group
        if src.is_dir():
            shutil.copytree(src, dest / "csv" / "scalars" / group, dirs_exist_ok=True)
            written += sorted((dest / "csv" / "scalars" / group).glob("*.csv"))
    # the learning-step count, for the stage rows of runs whose stages end without graduating
    updates = run / "csv" / "scalars" / "train" / "updates.csv"
    if updates.is_file():
        (dest / "csv" / "scalars" / "train").mkdir(parents=True, exist_ok=True)
        written.append(Path(shutil.copy2(updates, dest / "csv" / "scalars" / "train")))
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("run", type=Path)
    ap.add_argument("dest", type=Path)
    args = ap.parse_args()
    files = keep(args.run, args.dest)
    total = sum(f.stat().st_size for f in files)
    print(f"kept {len(files)} files, {total / 2**10:.0f} KiB in {args.dest}")


if __name__ == "__main__":
    main()
