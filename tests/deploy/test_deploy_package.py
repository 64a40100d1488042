"""panama.deploy: the robot side imports no torch or training; the export command keeps its name."""

from __future__ import annotations

import subprocess
import sys


def _run(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=120).stdout.strip()


def test_importing_deploy_loads_neither_torch_nor_training():
    code = ("import sys, panama.deploy as d; print([m for m in ('torch', 'panama.training', "
            "'panama.deploy.export') if m in sys.modules], d.OnnxPolicy.__module__)")
    assert _run(code) == "[] panama.deploy.runtime"


def test_export_onnx_loads_on_first_use_and_the_command_keeps_its_name():
    from panama.deploy import export, export_onnx

    assert export_onnx is export.export_onnx
    out = subprocess.run([sys.executable, "-m", "panama.export", "--help"], capture_output=True,
                         text=True, check=True, timeout=120).stdout
    assert "--onnx" in out and "Export a trained policy" in out
