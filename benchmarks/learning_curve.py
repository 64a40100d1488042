"""Greedy success vs agent-steps of a training run (stage and held-out evaluations), to docs/img/.

    # train ``experiment=learning_curve`` for 15 minutes (SIGTERM at the deadline), then plot
    python benchmarks/learning_curve.py --minutes 15 --run-dir /tmp/lc
    # plot (and tabulate) a run that already exists, e.g. one started with nohup
    python benchmarks/learning_curve.py --run-dir outputs/2026-12-12/07-34-16
    # extra Hydra overrides after --, another preset with --experiment
    python benchmarks/learning_curve.py --minutes 30 --run-dir /tmp/lc2 -- optim.lr=1e-4
    python benchmarks/learning_curve.py --minutes 10 --run-dir /tmp/p --experiment paper \
        -- curriculum.stop_stage=0 collector.start_method=fork

Reads the run's CSV scalars (``eval/success``: greedy success on 100 held-out episodes,
``episode/success``: the epsilon-greedy training episodes, ``train/wall_s``) and
``events.jsonl`` (graduations), prints how many agent-steps and minutes each stage took, and
writes the plot (default docs/img/learning_curve.png).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from panama.training.run_summary import read_events, read_scalar, stage_rows

REPO = Path(__file__).resolve().parents[1]


def train_for(
    minutes: float, run_dir: Path, overrides: list[str], experiment: str = "learning_curve"
) -> None:
    """Run ``python -m panama.train experiment=<experiment>`` and stop it at the deadline."""
    cmd = [
        sys.executable,
        "-m",
        "panama.train",
        f"experiment={experiment}",
        f"hydra.run.dir={run_dir}",
        *overrides,
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline"}
    proc = subprocess.Popen(cmd, env=env)
    deadline = time.monotonic() + 60.0 * minutes
    while proc.poll() is None and time.monotonic() < deadline:
        time.sleep(2.0)
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)  # graceful: the trainer checkpoints and stops workers
        proc.wait(timeout=120)


def plot(run: Path, out: Path, threshold: float = 0.9, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    evals, stages = read_scalar(run, "eval/success"), read_scalar(run, "eval/stage")
    train = read_scalar(run, "episode/success")
    fig, ax = plt.subplots(figsize=(8, 4.2), dpi=120)
    if train:
        ax.plot(
            [s / 1e6 for s, _ in train],
            [v for _, v in train],
            color="0.75",
            lw=0.8,
            label="training episodes (epsilon-greedy)",
        )
    for k in sorted({int(st) for _, st in stages}):
        pts = [(s, v) for (s, v), (_, st) in zip(evals, stages, strict=False) if int(st) == k]
        line = ax.plot(
            [s / 1e6 for s, _ in pts],
            [v for _, v in pts],
            marker="o",
            ms=3,
            label=f"stage {k}: greedy, stage evaluation",
        )
        held = [
            (s, v)
            for (s, v), (_, st) in zip(read_scalar(run, "eval/heldout_success"), stages, strict=False)
            if int(st) == k
        ]
        if held:
            ax.plot(
                [s / 1e6 for s, _ in held],
                [v for _, v in held],
                ls="--",
                marker="x",
                ms=3,
                color=line[0].get_color(),
                alpha=0.7,
                label=f"stage {k}: greedy, held-out MovingAI-style",
            )
    for e in read_events(run):
        if e["event"] == "graduated":
            ax.axvline(e["agent_steps"] / 1e6, color="green", ls=":", lw=1)
            ax.text(
                e["agent_steps"] / 1e6,
                1.02,
                f"stage {e['stage']} graduates",
                fontsize=7,
                ha="center",
            )
    ax.axhline(threshold, color="red", ls="--", lw=0.8, label=f"threshold {threshold}")
    ax.set(
        xlabel="agent-steps (millions)",
        ylabel="success rate",
        ylim=(0, 1.08),
        title=title or "PANAMA curriculum on CPU (2 cores)",
    )
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    print(f"wrote {out}")


OUTCOME = {"graduated": "graduated", "budget": "budget spent, moved on", "open": "not graduated"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--run-dir", type=Path, required=True)
    ap.add_argument("--minutes", type=float, default=0.0, help="train first (0 = only plot)")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "img" / "learning_curve.png")
    ap.add_argument("--title", default="", help="plot title")
    ap.add_argument("--experiment", default="learning_curve", help="preset to train")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides for the training run")
    args = ap.parse_args()
    if args.minutes > 0:
        train_for(args.minutes, args.run_dir, args.overrides, args.experiment)
    print(
        "| stage | name | ended | agent-steps | learning steps | minutes | evals "
        "| best greedy (stage eval) | last | best greedy (held-out) | held-out at graduation |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in stage_rows(args.run_dir):
        print(
            f"| {r['stage']} | {r['name']} | {OUTCOME[r['outcome']]} | "
            f"{r['agent_steps']:,} | {r['updates']:,} | {r['minutes']:.1f} | {r['evals']} | "
            f"{r['best']:.2f} | {r['last']:.2f} | {r['heldout_best']:.2f} | "
            f"{r['heldout_at_graduation']:.2f} |"
        )
    plot(args.run_dir, args.out, title=args.title)


if __name__ == "__main__":
    main()
