"""Deployment: export a trained policy to ONNX, and run the file on robots without torch.

- :mod:`panama.deploy.export`: :func:`export_onnx` and the ``python -m panama.export`` command
  (torch, the training's checkpoint loader and ``onnx``);
- :mod:`panama.deploy.runtime`: :class:`OnnxPolicy` (onnxruntime and numpy, never torch).

Importing this package loads only the runtime side, so a robot needs neither torch nor the
training code; ``export_onnx`` loads on first use. Both need the ``deploy`` extra
(``pip install 'panama[deploy]'``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from panama.deploy.runtime import ACTIONS_KEY, ENV_CONFIG_KEY, OnnxPolicy
from panama.utils.lazy import lazy_attributes

if TYPE_CHECKING:  # what __getattr__ loads on first use, for type checkers and IDEs
    from panama.deploy.export import export_onnx

__getattr__ = lazy_attributes(__name__, "panama.deploy.export:export_onnx")

__all__ = ["ACTIONS_KEY", "ENV_CONFIG_KEY", "OnnxPolicy", "export_onnx"]
