"""Observation layouts for stock models, as ready TorchRL transforms.

The env writes one layout: a channels-first window ``("agents", "observation", "spatial")``
(*B, N, C, V, V) beside the vector ``("agents", "observation", "vector")`` (*B, N, D). TorchRL's
``MultiAgentConvNet`` reads that window as it is. Two other layouts are common enough that every
user would write the same transforms:

- ``"flat"``: one vector per agent, ``FLAT`` (*B, N, C*V*V + D) = the flattened window, then the
  vector; for MLPs (TorchRL's ``MultiAgentMLP``, BenchMARL's ``Mlp``, which refuse
  multi-dimensional inputs).
- ``"channels_last"``: the window as an image ``SPATIAL_HWC`` (*B, N, V, V, C) beside the
  vector; for CNNs that read (H, W, C), such as BenchMARL's ``Cnn``.

Each is a composition of stock TorchRL transforms (so specs follow), applied with
``TransformedEnv(env, layout_transform("flat"))``; the replaced keys are removed so a model
that takes every observation leaf sees only the new layout.
"""

from __future__ import annotations

from collections.abc import Callable

from torchrl.envs import CatTensors, Compose, ExcludeTransform, FlattenObservation, Transform
from torchrl.envs.transforms import PermuteTransform

from panama import keys


def flat_observation() -> Transform:
    """SPATIAL (*B, N, C, V, V) and VECTOR (*B, N, D) -> FLAT (*B, N, C*V*V + D)."""
    return Compose(
        FlattenObservation(-3, -1, in_keys=[keys.SPATIAL], out_keys=[keys.SPATIAL],
                           allow_positive_dim=False),
        CatTensors([keys.SPATIAL, keys.VECTOR], out_key=keys.FLAT, del_keys=True, sort=False),
    )


def channels_last() -> Transform:
    """SPATIAL (*B, N, C, V, V) -> SPATIAL_HWC (*B, N, V, V, C); VECTOR is kept."""
    return Compose(
        PermuteTransform((-2, -1, -3), in_keys=[keys.SPATIAL], out_keys=[keys.SPATIAL_HWC]),
        ExcludeTransform(keys.SPATIAL),
    )


# Layout name -> the transform that produces it ("nested", the env's own, needs none)
LAYOUTS: dict[str, Callable[[], Transform] | None] = {
    "nested": None,
    "flat": flat_observation,
    "channels_last": channels_last,
}


def layout_transform(name: str) -> Transform | None:
    """The transform of layout ``name`` (a key of ``LAYOUTS``); None for ``"nested"``."""
    if name not in LAYOUTS:
        raise ValueError(f"unknown observation layout {name!r}; expected one of {sorted(LAYOUTS)}")
    make = LAYOUTS[name]
    return None if make is None else make()


__all__ = ["LAYOUTS", "channels_last", "flat_observation", "layout_transform"]
