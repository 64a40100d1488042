"""What a clone carries: no run checkpoints outside the shipped policies and test fixtures, no
docs asset over ~1 MB, and a training guide without the lab log (that lives in docs/experiments)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MAX_DOCS_ASSET = 1_100_000  # bytes: GIFs are short clips, checkpoints are not committed


def tracked_files() -> list[Path]:
    proc = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=False)
    if proc.returncode != 0:
        pytest.skip("not a git checkout")
    return [Path(p) for p in proc.stdout.decode().split("\0") if p]


def test_checkpoints_live_only_in_the_package_and_the_test_fixtures():
    weights = [p for p in tracked_files() if p.suffix in {".pt", ".pth", ".ckpt"}]
    stray = [p for p in weights if p.parts[:2] != ("panama", "pretrained")
             and "fixtures" not in p.parts]
    assert not stray, f"checkpoints belong in panama/pretrained/ or a test fixture: {stray}"


def test_docs_assets_stay_small():
    big = [(str(p), (REPO / p).stat().st_size) for p in tracked_files()
           if p.parts[0] == "docs" and (REPO / p).is_file()
           and (REPO / p).stat().st_size > MAX_DOCS_ASSET]
    assert not big, f"docs files over {MAX_DOCS_ASSET} bytes (shorten the clip): {big}"


def test_the_training_guide_is_a_guide():
    text = (REPO / "docs" / "training.md").read_text()
    assert len(text.splitlines()) < 300
    prose = re.sub(r"\]\([^)]*\)", "]", text)  # link targets may name docs/experiments/<date>-*
    assert not re.findall(r"\b20\d\d-\d\d-\d\d\b", prose), "dates belong in docs/experiments/"
    hashes = [h for h in re.findall(r"\b[0-9a-f]{7,40}\b", prose)
              if re.search(r"\d", h) and re.search(r"[a-f]", h)]
    assert not hashes, f"commit hashes belong in docs/experiments/: {hashes}"
