"""The one place that knows which PyTorch / TorchRL / tensordict panama runs on.

panama is tested on torch 2.14.1-2.16, TorchRL 0.14.1-0.15 and tensordict 0.14.3-0.15 (the
table of every combination is in docs/compatibility.md). What differs between those releases,
and what can go wrong with a given build, is handled here and nowhere else:

- **The prioritized-replay extension.** TorchRL's sum/min segment trees are C++ code
  (``torchrl._torchrl``) compiled against one torch ABI; with another torch build the shared
  library fails to load and TorchRL only fails later, when a prioritized buffer is built, with
  "SumSegmentTreeFp32 is not available". TorchRL has no pure-Python prioritized sampler to fall
  back to, so :func:`require_replay_extension` refuses up front (the learner and
  ``make_replay_buffer`` call it before any worker or demonstration exists), naming the
  versions found, the ranges needed and the loader's own error.
- **Collectors.** Importing ``torchrl.collectors`` defines TorchRL's legacy ``WeightUpdaterBase``
  subclasses, each of which emits a ``DeprecationWarning`` at class creation (panama uses none
  of them: weights travel through weight-sync schemes). Those class-creation warnings, and only
  those, are silenced while TorchRL is imported here; import the collector classes from this
  module so that this import comes first.
- **Defaults about to change.** TorchRL 0.14 and 0.15 warn (``FutureWarning``) that their
  collectors will append policy transforms by default; panama's collectors say no explicitly.
- **Weight sync.** TorchRL 0.15 asks every multi-process collector to say whether its
  shared-memory weight scheme is ``atomic`` (its default flips in 0.16) and warns otherwise.
  panama keeps one behaviour on every version: the collectors below pass
  ``SharedMemWeightSyncScheme(atomic=False)``, which is what 0.14 does without being asked (the
  workers hold the collector's copy of the actor in shared memory; the learner's explicit pushes
  write into it).
"""

from __future__ import annotations

import functools
import importlib.metadata
import inspect
import warnings
from typing import Any

import torch.nn as nn

# The tested ranges; pyproject.toml declares the same ones (a test keeps the two equal).
SUPPORTED: dict[str, str] = {
    "torch": ">=2.14.1,<2.17",
    "torchrl": ">=0.14.1,<0.16",
    "tensordict": ">=0.14.3,<0.16",
}
# The set the full test suite runs on (the `known-good` extra, the README's install).
KNOWN_GOOD: dict[str, str] = {"torch": "2.14.1", "torchrl": "0.14.1", "tensordict": "0.14.3"}

# TorchRL's own deprecated weight updaters announce themselves when torchrl.collectors defines
# them (``WeightUpdaterBase.__init_subclass__``); the message names the subclass being created.
_LEGACY_UPDATER_WARNING = r"Creating \w+ which inherits from WeightUpdaterBase is deprecated"


def versions() -> dict[str, str]:
    """Installed versions of torch, torchrl and tensordict (``"missing"`` when not installed)."""
    found = {}
    for name in SUPPORTED:
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = "missing"
    return found


def describe_stack() -> str:
    """``torch 2.16.0, torchrl 0.15.0, tensordict 0.15.7`` (what a message about them shows)."""
    return ", ".join(f"{name} {version}" for name, version in versions().items())


def _supported_text() -> str:
    return ", ".join(f"{name}{spec}" for name, spec in SUPPORTED.items())


class ReplayExtensionError(RuntimeError):
    """TorchRL's prioritized-replay extension does not load with the installed torch."""


@functools.cache
def replay_extension_error() -> str | None:
    """Why TorchRL's prioritized-replay extension is unusable here, or None when it works."""
    try:
        import torchrl._torchrl  # noqa: F401  (the compiled segment trees)
    except ImportError as err:
        return f"{type(err).__name__}: {err}"
    from torchrl.data.replay_buffers.samplers import prioritized

    if prioritized.SumSegmentTreeFp32 is None or prioritized.MinSegmentTreeFp32 is None:
        return "torchrl._torchrl loads but does not provide SumSegmentTreeFp32/MinSegmentTreeFp32"
    return None


def replay_extension_message(error: str) -> str:
    """The refusal a user sees: the versions found, the versions needed, what to do."""
    pins = " ".join(f"{name}=={version}" for name, version in KNOWN_GOOD.items())
    return (
        "panama's prioritized replay needs TorchRL's C++ extension (torchrl._torchrl), and it "
        f"does not load with the installed builds ({describe_stack()}): {error}. "
        f"panama is tested with {_supported_text()} (docs/compatibility.md lists which "
        "combinations load the extension); TorchRL has no pure-Python prioritized sampler to "
        "fall back to. Install a TorchRL wheel built for this torch, or the known-good set: "
        f"pip install -e '.[known-good]' ({pins})."
    )


def require_replay_extension() -> None:
    """Raise :class:`ReplayExtensionError` (found versions, needed ranges, the loader's error)
    unless TorchRL's prioritized replay can be built here. Cheap after the first call."""
    error = replay_extension_error()
    if error is not None:
        raise ReplayExtensionError(replay_extension_message(error))


with warnings.catch_warnings():
    warnings.filterwarnings("ignore", _LEGACY_UPDATER_WARNING, DeprecationWarning)
    import torchrl.collectors as _collectors
    from torchrl.weight_update import SharedMemWeightSyncScheme

BaseCollector = _collectors.BaseCollector

# TorchRL 0.15 added the `atomic` switch (and warns when it is left out); 0.14 has none.
SCHEME_HAS_ATOMIC = "atomic" in inspect.signature(SharedMemWeightSyncScheme.__init__).parameters


def collector_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with panama's choice where TorchRL's default is about to change (the caller's
    own value wins): ``auto_register_policy_transforms=False``. panama's policies are not
    recurrent, so the ``InitTracker`` TorchRL would append (from 0.16 on; 0.14 and 0.15 warn
    that they will) adds only an unused ``is_init`` entry to every step."""
    return {"auto_register_policy_transforms": False, **kwargs}


def weight_sync_kwargs(policy: Any, kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` for a multi-process collector, plus the explicit non-atomic shared-memory
    scheme where TorchRL asks for one (an ``nn.Module`` policy and no scheme or updater of the
    caller's own); unchanged on TorchRL 0.14, which uses that scheme by default."""
    if (
        SCHEME_HAS_ATOMIC
        and isinstance(policy, nn.Module)
        and kwargs.get("weight_sync_schemes") is None
        and kwargs.get("weight_updater") is None
    ):
        scheme = SharedMemWeightSyncScheme(atomic=False)
        kwargs = {**kwargs, "weight_sync_schemes": {"policy": scheme}}
    return kwargs


def _policy_argument(args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
    return args[1] if len(args) > 1 else kwargs.get("policy")


class Collector(_collectors.Collector):
    """TorchRL's in-process ``Collector`` with :func:`collector_kwargs` as defaults."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **collector_kwargs(kwargs))


class MultiAsyncCollector(_collectors.MultiAsyncCollector):
    """TorchRL's ``MultiAsyncCollector``, one weight-sync behaviour on 0.14 and 0.15."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs = weight_sync_kwargs(_policy_argument(args, kwargs), collector_kwargs(kwargs))
        super().__init__(*args, **kwargs)


class MultiSyncCollector(_collectors.MultiSyncCollector):
    """TorchRL's ``MultiSyncCollector``, one weight-sync behaviour on 0.14 and 0.15."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs = weight_sync_kwargs(_policy_argument(args, kwargs), collector_kwargs(kwargs))
        super().__init__(*args, **kwargs)


@functools.cache
def ray_collector_class() -> type:
    """TorchRL's ``RayCollector`` whose actors' collectors get :func:`collector_kwargs` (imports
    Ray; the distributed package's legacy updaters warn at import like those above)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", _LEGACY_UPDATER_WARNING, DeprecationWarning)
        from torchrl.collectors.distributed import RayCollector

    class PanamaRayCollector(RayCollector):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            per_actor = kwargs.get("collector_kwargs") or {}
            if isinstance(per_actor, dict):
                kwargs["collector_kwargs"] = collector_kwargs(per_actor)
            else:
                kwargs["collector_kwargs"] = [collector_kwargs(k) for k in per_actor]
            super().__init__(*args, **kwargs)

    return PanamaRayCollector


__all__ = [
    "KNOWN_GOOD",
    "RAY_CONNECT_TIMEOUT_S",
    "SCHEME_HAS_ATOMIC",
    "SUPPORTED",
    "BaseCollector",
    "Collector",
    "MultiAsyncCollector",
    "MultiSyncCollector",
    "ReplayExtensionError",
    "collector_kwargs",
    "describe_stack",
    "extend_ray_connect_timeout",
    "ray_collector_class",
    "replay_extension_error",
    "replay_extension_message",
    "require_replay_extension",
    "versions",
    "weight_sync_kwargs",
]


RAY_CONNECT_TIMEOUT_S = 600.0


def extend_ray_connect_timeout(seconds: float = RAY_CONNECT_TIMEOUT_S) -> bool:
    """Let TorchRL's Ray weight sync wait ``seconds`` for the actors to connect; False where
    this TorchRL has no such wait to extend.

    TorchRL 0.14 waits a fixed 60 s (``torchrl.weight_update._ray._DIST_TIMEOUT``, no option):
    on a busy machine an actor's start alone (a fresh Python importing torch and the env) can
    take longer, and the run fails with ``DistStoreError: wait timeout after 60000ms``. The
    wait only bounds a hang; a longer one costs nothing when the actors are quick."""
    from datetime import timedelta

    try:
        from torchrl.weight_update import _ray as sync  # private: where the wait is set
    except ImportError:
        return False
    if not isinstance(getattr(sync, "_DIST_TIMEOUT", None), timedelta):
        return False
    sync._DIST_TIMEOUT = max(sync._DIST_TIMEOUT, timedelta(seconds=float(seconds)))
    return True
