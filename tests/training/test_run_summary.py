"""What a run dir says about itself: scalars with rolled-back branches, per-stage rows."""

from __future__ import annotations

from pathlib import Path

from panama.training.run_summary import read_scalar


def test_a_rolled_back_branch_is_dropped(tmp_path: Path):
    folder = tmp_path / "csv" / "scalars" / "eval"
    folder.mkdir(parents=True)
    # 100..300 logged, then the run resumed from a checkpoint at 150 and logged 200 and 250
    (folder / "success.csv").write_text("100,0.1\n200,0.2\n300,0.3\n200,0.5\n250,0.6\n")
    assert read_scalar(tmp_path, "eval/success") == [(100.0, 0.1), (200.0, 0.5), (250.0, 0.6)]
    assert read_scalar(tmp_path, "eval/missing") == []
    (folder / "loss.csv").write_text("0,1.0\n0,0.9\n0,0.8\n50,0.7\n")  # pretraining at step 0
    assert [v for _, v in read_scalar(tmp_path, "eval/loss")] == [1.0, 0.9, 0.8, 0.7]
