"""A non-editable install must still find the YAML configs (see docs/getting-started.md): build the wheel and
compose the default config from it, with the editable source tree hidden."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

PROBE = r"""
import runpy, sys
sys.meta_path = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
sys.path = [p for p in sys.path if p not in ("", ".", {repo!r})]
sys.path.insert(0, {site!r})
import panama.conf
assert panama.conf.__file__.startswith({site!r}), panama.conf.__file__
sys.argv = ["panama.train", "--cfg", "job"]
runpy.run_module("panama.train", run_name="__main__")
"""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    cmd = [
        sys.executable,
        "-m",
        "pip",
        "wheel",
        "-q",
        str(REPO),
        "--no-deps",
        "--no-build-isolation",
        "-w",
        str(out),
    ]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    (whl,) = out.glob("panama-*.whl")
    return whl


def test_wheel_ships_every_config_file(wheel: Path):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {
        "panama/conf/" + p.relative_to(REPO / "conf").as_posix()
        for p in (REPO / "conf").rglob("*.yaml")
    }
    assert expected, "conf/ has no YAML files"
    assert expected <= names, f"missing from wheel: {sorted(expected - names)}"


def test_default_config_composes_from_the_wheel(wheel: Path, tmp_path: Path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = PROBE.format(repo=str(REPO), site=str(site))
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "seed:" in proc.stdout


def test_wheel_ships_every_pretrained_policy(wheel: Path):
    names = set(zipfile.ZipFile(wheel).namelist())
    folder = REPO / "panama" / "pretrained"
    expected = {f"panama/pretrained/{p.name}" for p in folder.iterdir() if p.suffix in (".pt", ".json")}
    assert expected <= names, f"missing from wheel: {sorted(expected - names)}"
