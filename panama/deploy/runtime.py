"""Run an exported policy (``python -m panama.export``) on one robot or a batch, with onnxruntime.

Each robot runs its own copy on its own observation, as PANAMA is meant to be deployed::

    policy = OnnxPolicy("panama.onnx")
    action = policy.act(spatial, vector)  # (B, 4, V, V), (B, D) float32 -> (B,) int64

``onnxruntime`` is an optional dependency (``pip install 'panama[deploy]'``); this module
imports it only when a policy is opened, and never imports torch.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

ENV_CONFIG_KEY = "panama.env_config"  # written by panama.deploy.export
ACTIONS_KEY = "panama.actions"


class OnnxPolicy:
    """A Q-network in an ONNX file: observations in, Q-values or greedy actions out.

    Args:
        path: the ``.onnx`` file.
        threads: intra-op threads of the session (1 suits one robot's single observation).
    """

    def __init__(self, path: str | Path, threads: int = 1) -> None:
        try:
            import onnxruntime as ort
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError("OnnxPolicy needs onnxruntime: pip install 'panama[deploy]'") from exc
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = int(threads)
        opts.inter_op_num_threads = 1
        self.session = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
        meta = self.session.get_modelmeta().custom_metadata_map
        self.env_config: dict[str, Any] = json.loads(meta.get(ENV_CONFIG_KEY, "{}"))
        self.actions: list[str] = json.loads(meta.get(ACTIONS_KEY, "[]"))
        self._spatial_shape = tuple(self.session.get_inputs()[0].shape[1:])

    def q_values(self, spatial: np.ndarray, vector: np.ndarray) -> np.ndarray:
        """(B, 4, V, V), (B, D) -> (B, 5) float32; one unbatched observation is accepted too."""
        spatial = np.asarray(spatial, dtype=np.float32)
        vector = np.asarray(vector, dtype=np.float32)
        if spatial.ndim == 3:
            spatial, vector = spatial[None], vector[None]
        if tuple(spatial.shape[1:]) != self._spatial_shape:
            raise ValueError(
                f"spatial observation of shape {spatial.shape[1:]}, the policy expects "
                f"{self._spatial_shape}"
            )
        feeds = {"spatial": np.ascontiguousarray(spatial), "vector": np.ascontiguousarray(vector)}
        return self.session.run(["q_values"], feeds)[0]

    def act(self, spatial: np.ndarray, vector: np.ndarray, temperature: float = 0.0,
            rng: np.random.Generator | None = None) -> np.ndarray:
        """Actions (B,) int64 (stay, up, down, left, right = 0..4): greedy with
        ``temperature=0``, else drawn from softmax(Q / temperature) with ``rng`` (how the
        ``panama_sample`` evaluation entries act; ``panama.models.sampling`` says why)."""
        q = self.q_values(spatial, vector)
        if temperature <= 0:
            return q.argmax(-1).astype(np.int64)
        rng = rng if rng is not None else np.random.default_rng()
        z = q.astype(np.float64) / temperature
        p = np.exp(z - z.max(-1, keepdims=True))
        cum = np.cumsum(p / p.sum(-1, keepdims=True), -1)
        u = rng.random((q.shape[0], 1))
        return np.minimum((u > cum).sum(-1), q.shape[-1] - 1).astype(np.int64)


__all__ = ["ACTIONS_KEY", "ENV_CONFIG_KEY", "OnnxPolicy"]
