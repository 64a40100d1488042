"""Copy what must last of a training run into the repo: config, events, evaluations, checkpoints.

    python benchmarks/keep_run.py /work/runs/full-1 docs/runs/2026-12-15-curriculum

Kept: ``config.yaml``, ``git_revision.txt``, ``events.jsonl``, the ``eval/`` and ``pretrain/``
CSV scalars and ``train/updates`` (for re-plotting with ``learning_curve.py``), ``last.pt``
whole (the run continues from it with ``resume=``), and each ``stage<k>.pt`` without its
optimizer and target network (a policy file ``load_policy`` reads: ~0.7 MB instead of 2.7 MB).
Never the replay buffer.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from panama.pretrained.ship import policy_payload
from panama.training.checkpoint import load_checkpoint, save_atomic

RUN_KEYS = ("state", "config")  # kept beside the policy: where the run stood, what it ran


def keep(run: Path, dest: Path) -> list[Path]:
    """Copy the lasting part of ``run`` into ``dest``; returns the files written."""
    dest.mkdir(parents=True, exist_ok=True)
    written = []
    for name in ("config.yaml", "git_revision.txt", "events.jsonl", "last.pt"):
        if (run / name).is_file():
            shutil.copy2(run / name, dest / name)
            written.append(dest / name)
    for group in ("eval", "pretrain"):
        src = run / "csv" / "scalars" / group
        if src.is_dir():
            shutil.copytree(src, dest / "csv" / "scalars" / group, dirs_exist_ok=True)
            written += sorted((dest / "csv" / "scalars" / group).glob("*.csv"))
    # the learning-step count, for the stage rows of runs whose stages end without graduating
    updates = run / "csv" / "scalars" / "train" / "updates.csv"
    if updates.is_file():
        (dest / "csv" / "scalars" / "train").mkdir(parents=True, exist_ok=True)
        written.append(Path(shutil.copy2(updates, dest / "csv" / "scalars" / "train")))
    for stage in sorted(run.glob("stage*.pt")):
        payload = load_checkpoint(stage)
        policy = policy_payload(stage) | {k: payload[k] for k in RUN_KEYS if k in payload}
        written.append(save_atomic(policy, dest / stage.name))
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("run", type=Path)
    ap.add_argument("dest", type=Path)
    args = ap.parse_args()
    files = keep(args.run, args.dest)
    total = sum(f.stat().st_size for f in files)
    print(f"kept {len(files)} files, {total / 2**20:.1f} MiB in {args.dest}")


if __name__ == "__main__":
    main()
