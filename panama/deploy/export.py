"""Export a trained policy's Q-network to ONNX, for robots that run it without torch.

    python -m panama.export panama --onnx panama.onnx
    python -m panama.export outputs/2026-12-15/10-00-00 --onnx run.onnx

The file maps one robot's observation (or a batch of them) to its five Q-values; the action is
their argmax. Inputs ``spatial`` (B, 4, V, V) float32 and ``vector`` (B, D) float32 are exactly
the env's ``("agents", "observation", "spatial" | "vector")`` per agent; output ``q_values``
(B, 5) float32 in the order stay, up, down, left, right. The batch size is free. The env config
the policy was trained with travels in the file's metadata (``panama.env_config``, JSON), so the
robot side knows the field of view and waypoint count it must build observations for.
:class:`panama.deploy.runtime.OnnxPolicy` runs the file with onnxruntime.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import torch

from panama.deploy.runtime import ACTIONS_KEY, ENV_CONFIG_KEY
from panama.maps.grid import ACTION_NAMES
from panama.training.checkpoint import load_qnet, observation_shape

MAX_BATCH = 65536


def export_onnx(policy: str | Path, out: str | Path) -> Path:
    """Write the Q-network of ``policy`` (shipped name, checkpoint or run dir) to ``out``."""
    import onnx  # optional dependency: pip install 'panama[deploy]'

    qnet, env_cfg = load_qnet(policy)
    shape = observation_shape(env_cfg)
    example = (torch.zeros(2, *shape.spatial), torch.zeros(2, shape.vector))
    batch = torch.export.Dim("batch", min=1, max=MAX_BATCH)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(
        qnet,
        example,
        str(out),
        input_names=["spatial", "vector"],
        output_names=["q_values"],
        dynamic_shapes={"spatial": {0: batch}, "vector": {0: batch}},
        dynamo=True,
        verbose=False,
    )
    model = onnx.load(str(out))
    meta = {
        ENV_CONFIG_KEY: json.dumps(dataclasses.asdict(env_cfg), default=str),
        ACTIONS_KEY: json.dumps(list(ACTION_NAMES)),
    }
    for key, value in meta.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(model, str(out))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("policy", help="shipped policy name (panama, panama_net), checkpoint or run dir")
    ap.add_argument("--onnx", required=True, type=Path, help="output .onnx file")
    args = ap.parse_args()
    path = export_onnx(args.policy, args.onnx)
    print(f"wrote {path} ({path.stat().st_size / 2**10:.0f} KiB)")


if __name__ == "__main__":
    main()
