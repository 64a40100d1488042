"""The heat-map CLI writes a PNG; importing panama.wireless stays light."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from panama.wireless import NetworkTwin
from panama.wireless.plot import main, plot_twin


def test_import_does_not_pull_matplotlib_or_hydra() -> None:
    code = (
        "import sys, panama.wireless; "
        "print(any(m.split('.')[0] in ('matplotlib', 'hydra') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_plot_twin_writes_png(tmp_path: Path, small_grid, small_cfg) -> None:
    twin = NetworkTwin(small_grid, small_cfg, seed=0)
    out = plot_twin(twin, tmp_path / "sub" / "sinr.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_on_a_family_map(tmp_path: Path, capsys) -> None:
    out = tmp_path / "room.png"
    main(["--map", "room-32-32-4", "--out", str(out), "--seed", "1"])
    assert out.stat().st_size > 1000
    assert "wrote" in capsys.readouterr().out
    assert np.frombuffer(out.read_bytes()[:4], dtype=np.uint8).tolist() == [0x89, 0x50, 0x4E, 0x47]
