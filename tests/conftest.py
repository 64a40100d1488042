"""Shared fixtures: the team's MovingAI files (skipped when absent) and tiny ASCII maps."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _movingai_root() -> Path:
    env = os.environ.get("PANAMA_MOVINGAI_DIR")
    return Path(env) if env else REPO.parent / "shared" / "movingai"


@pytest.fixture(scope="session")
def movingai_dir() -> Path:
    """``../shared/movingai`` (or $PANAMA_MOVINGAI_DIR); the test skips when it is absent."""
    root = _movingai_root()
    if not (root / "maps").is_dir():
        pytest.skip(f"MovingAI files not found at {root}")
    return root


@pytest.fixture(scope="session")
def pogema_dir() -> Path:
    """``../shared/pogema-benchmark`` (or $PANAMA_POGEMA_DIR): the POGEMA benchmark's instances
    with published results, for evaluation tests only; the test skips when it is absent."""
    env = os.environ.get("PANAMA_POGEMA_DIR")
    root = Path(env) if env else REPO.parent / "shared" / "pogema-benchmark"
    if not (root / "published.csv").is_file():
        pytest.skip(f"POGEMA benchmark files not found at {root}")
    return root


CORRIDOR = """
.....
"""

POCKET = """
#.###
.....
"""

OPEN_3X3 = """
...
...
...
"""


@pytest.fixture()
def ascii_maps() -> dict[str, str]:
    return {"corridor": CORRIDOR, "pocket": POCKET, "open3": OPEN_3X3}


@pytest.fixture(scope="module")
def ray_cluster():
    """A private local Ray cluster (2 CPUs, listening on 127.0.0.1 only) for one test module,
    always shut down after it; tests skip when Ray is not installed. ``RAY_ADDRESS`` is
    ignored, so no test joins any other cluster."""
    ray = pytest.importorskip("ray")
    from panama.utils.ray_runtime import RayConfig, init_kwargs, loopback_only

    saved = os.environ.pop("RAY_ADDRESS", None)
    loopback_only(ray)
    ray.init(**init_kwargs(RayConfig(num_cpus=2)))
    try:
        yield ray
    finally:
        ray.shutdown()
        if saved is not None:
            os.environ["RAY_ADDRESS"] = saved
