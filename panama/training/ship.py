"""Turn a finished training run into a shipped policy: ``<name>.pt`` plus its ``<name>.json``.

    python -m panama.training.ship /work/runs/full-2 --name panama

Takes the checkpoint of the last graduated stage (``stage<k>.pt``; ``--checkpoint`` picks
another), keeps only what ``load_policy`` reads (weights, model and env config: ~0.7 MB, no
optimizer, target network or replay), and writes beside it a record of how it was made: the
resolved training config, the git revision and one row per curriculum stage (agent-steps,
learning steps, minutes, best greedy success on the stage's evaluation and on held-out
MovingAI-style instances). Both files are written atomically.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

from panama.pretrained import CARD_SUFFIX, PRETRAINED_DIR, WEIGHTS_SUFFIX
from panama.training.checkpoint import (
    FORMAT_MARKER,
    FORMAT_MARKER_KEY,
    load_checkpoint,
    save_atomic,
)
from panama.training.run_summary import stage_rows

POLICY_KEYS = (FORMAT_MARKER_KEY, "format", "model_config", "env_config", "model")


IMITATION_ROUNDS = "rounds.jsonl"  # written by an imitation run (panama.training.imitation)


def _rounds(run: Path) -> list[dict[str, Any]]:
    path = run / IMITATION_ROUNDS
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()] \
        if path.is_file() else []


def final_checkpoint(run: Path) -> Path:
    """``stage<k>.pt`` of the highest graduated stage k (an imitation run: ``round<r>.pt`` of
    the round chosen on held-out instances); FileNotFoundError when none exists."""
    rounds = _rounds(run)
    if rounds:
        from panama.training.imitation.run import best_round

        return run / f"round{best_round(rounds)}.pt"
    stages = sorted(run.glob("stage*.pt"), key=lambda p: int(p.stem.removeprefix("stage")))
    if not stages:
        raise FileNotFoundError(f"{run} has no stage<k>.pt: no stage graduated in this run")
    return stages[-1]


def policy_payload(checkpoint: Path) -> dict[str, Any]:
    """The part of a checkpoint a policy needs (what ``load_policy`` reads)."""
    payload = load_checkpoint(checkpoint)
    # checkpoints from before the format marker get it here (load_checkpoint checked them)
    missing = [k for k in POLICY_KEYS if k not in payload and k != FORMAT_MARKER_KEY]
    if missing:
        raise ValueError(f"{checkpoint}: not a policy checkpoint, missing {missing}")
    return {k: payload[k] for k in POLICY_KEYS if k in payload} | {FORMAT_MARKER_KEY: FORMAT_MARKER}


def _text(path: Path, missing: str = "") -> str:
    return path.read_text() if path.is_file() else missing


def _revision(run: Path) -> str:
    return _text(run / "git_revision.txt", "unknown").strip()


def make_card(run: Path, checkpoint: Path, earlier: Path | None = None) -> dict[str, Any]:
    """How the policy was made: config text, git revision, the per-stage table.

    ``earlier``: the run whose graduate this one started from (``init_from`` and
    ``curriculum.start_stage=k``): its stages before k lead the table, and its revision and
    config are kept under ``earlier``.
    """
    rounds = _rounds(run)
    if rounds:
        return _imitation_card(run, checkpoint, rounds)
    stages = stage_rows(run)
    card: dict[str, Any] = {
        "source_checkpoint": checkpoint.name,
        "git_revision": _revision(run),
        "config": _text(run / "config.yaml"),
        "stages": stages,
    }
    if earlier is not None:
        first = min((s["stage"] for s in stages), default=0)
        before = [s | {"run": earlier.name} for s in stage_rows(earlier) if s["stage"] < first]
        card["stages"] = before + [s | {"run": run.name} for s in stages]
        card["earlier"] = {"run": earlier.name, "git_revision": _revision(earlier),
                           "config": _text(earlier / "config.yaml")}
    return card


def _imitation_card(run: Path, checkpoint: Path, rounds: list[dict[str, Any]]) -> dict[str, Any]:
    """An imitation run's record: its rounds (labels, fitting, held-out results) and, when it
    started from a shipped policy, that policy's own card (its stages lead the table)."""
    import yaml

    config = _text(run / "config.yaml")
    source = (yaml.safe_load(config) or {}).get("init_from") if config else None
    card: dict[str, Any] = {
        "recipe": "imitation",
        "source_checkpoint": checkpoint.name,
        "git_revision": _revision(run),
        "config": config,
        "rounds": rounds,
        "stages": [],
    }
    from panama.pretrained import card as shipped_card
    from panama.pretrained import is_pretrained

    if isinstance(source, str) and is_pretrained(source):
        earlier = shipped_card(source)
        card["stages"] = [st | {"run": st.get("run", source)} for st in earlier.get("stages", [])]
        card["earlier"] = {"policy": source, "git_revision": earlier.get("git_revision"),
                           "config": earlier.get("config")}
    return card


def _write_text_atomic(text: str, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def ship(
    run: Path, name: str, dest: Path = PRETRAINED_DIR, checkpoint: Path | None = None,
    earlier: Path | None = None,
) -> tuple[Path, Path]:
    """Write ``dest/<name>.pt`` and ``dest/<name>.json`` from the run dir ``run``."""
    if not name.isidentifier():
        raise ValueError(f"policy name {name!r} must be a Python identifier (e.g. panama_net)")
    checkpoint = checkpoint or final_checkpoint(run)
    card = make_card(run, checkpoint, earlier)  # first: it may read the card being replaced
    weights = save_atomic(policy_payload(checkpoint), dest / f"{name}{WEIGHTS_SUFFIX}")
    card_path = dest / f"{name}{CARD_SUFFIX}"
    _write_text_atomic(json.dumps(card, indent=1, default=float), card_path)
    return weights, card_path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("run", type=Path, help="training run dir")
    ap.add_argument("--name", required=True, help="the policy's name, e.g. panama or panama_net")
    ap.add_argument("--checkpoint", type=Path, default=None, help="default: last stage<k>.pt")
    ap.add_argument("--dest", type=Path, default=PRETRAINED_DIR)
    ap.add_argument("--earlier", type=Path, default=None,
                    help="the run this one continued from (init_from + start_stage)")
    args = ap.parse_args()
    weights, card_path = ship(args.run, args.name, args.dest, args.checkpoint, args.earlier)
    size = weights.stat().st_size / 2**20
    print(f"wrote {weights} ({size:.2f} MiB) and {card_path}")


if __name__ == "__main__":
    main()
