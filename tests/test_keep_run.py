"""benchmarks/keep_run.py keeps what a run's summary needs and no checkpoint."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

from test_pretrained import _run_dir

from panama.training.run_summary import stage_rows

REPO = Path(__file__).resolve().parents[1]


def _keep_module():
    spec = importlib.util.spec_from_file_location("keep_run", REPO / "benchmarks" / "keep_run.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_kept_run_summarizes_like_the_run_and_keeps_no_checkpoint(tmp_path: Path):
    run = _run_dir(tmp_path)  # stage 0 graduated at 400 agent-steps (50 learning steps)
    with (run / "events.jsonl").open("a") as f:  # stage 1 left on its budget at 900
        f.write(json.dumps({"event": "stage_start", "agent_steps": 900, "wall_s": 300.0,
                            "stage": 2, "name": "S2"}) + "\n")
    scalars = run / "csv" / "scalars"
    for group in ("eval", "train", "episode"):
        (scalars / group).mkdir(parents=True)
    (scalars / "eval" / "success.csv").write_text("400,0.93\n")
    (scalars / "eval" / "stage.csv").write_text("400,0\n")
    (scalars / "train" / "updates.csv").write_text("100,5\n400,50\n900,90\n")
    (scalars / "train" / "loss.csv").write_text("100,0.5\n")
    (scalars / "episode" / "length.csv").write_text("1,1\n")
    dest = tmp_path / "kept"
    written = _keep_module().keep(run, dest)
    rows = stage_rows(dest)
    assert repr(rows) == repr(stage_rows(run))  # repr: NaN (no held-out) equals NaN
    assert (rows[1]["outcome"], rows[1]["updates"]) == ("budget", 40)  # from train/updates
    kept = {p.relative_to(dest).as_posix() for p in written}
    assert kept == {"config.yaml", "git_revision.txt", "events.jsonl",
                    "csv/scalars/eval/success.csv", "csv/scalars/eval/stage.csv",
                    "csv/scalars/train/updates.csv"}
    assert list(run.glob("*.pt")) and not list(dest.rglob("*.pt"))  # the run had checkpoints
    assert not (dest / "csv" / "scalars" / "train" / "loss.csv").exists()
