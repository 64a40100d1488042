"""Joining or starting the Ray cluster that ``collector=ray`` and ``executor=ray`` run on.

Ray is optional (``pip install 'panama[dist]'``); nothing imports it until a run asks for it.
:func:`ray_runtime` is the one place a run connects: ``address="local"`` starts a private
single-node cluster inside this process, bound to 127.0.0.1 so nothing listens on the network,
and stops it again; ``"auto"`` joins the cluster started on this machine with ``ray start``;
``"<host>:<port>"`` or ``"ray://<host>:10001"`` joins one elsewhere. A runtime that is already
up (a Hydra Ray-launcher job, a notebook, a test fixture) is used as it is and left running, so
whoever started it also stops it.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from panama.utils.validate import require_bool, require_int

log = logging.getLogger(__name__)

LOOPBACK = "127.0.0.1"
# Ray's switch for single-machine runtimes (its default on macOS and Windows): node addresses are
# the loopback address, so a private cluster is reachable from this machine only. Read by Ray at
# import; set in the environment too, so the processes Ray starts see it.
SINGLE_NODE_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
INSTALL_HINT = "pip install 'panama[dist]' (or: pip install 'ray[default]>=2.30')"


@dataclass
class RayConfig:
    """Which Ray cluster to use (the ``ray`` group of training and evaluation).

    Attributes:
        address: ``local`` (start a private cluster in this process with this machine's CPUs,
            or ``num_cpus``), ``auto`` (the cluster ``ray start --head`` runs on this machine),
            or a cluster address ``<host>:6379`` / ``ray://<host>:10001``.
        num_cpus: CPUs a ``local`` cluster offers (None = all of this machine's); ignored when
            joining a cluster, whose nodes declare their own.
        namespace: Ray namespace of the run's actors (keeps them apart from other users').
        log_to_driver: show the workers' stdout/stderr in this terminal (their errors reach
            the driver as exceptions either way).
    """

    address: str = "local"
    num_cpus: int | None = None
    namespace: str = "panama"
    log_to_driver: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.address, str) or not self.address.strip():
            raise ValueError(f"ray.address must be 'local', 'auto' or host:port, got "
                             f"{self.address!r}")
        if self.num_cpus is not None:
            require_int("ray.num_cpus", self.num_cpus, 1)
        require_bool("ray.log_to_driver", self.log_to_driver)


def import_ray() -> ModuleType:
    """``ray``, or an ImportError that says how to install it."""
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - ray is in the dev extra
        raise ImportError(f"this option runs on Ray, which is not installed: {INSTALL_HINT}"
                          ) from exc
    return ray


def loopback_only(ray: ModuleType) -> None:
    """Make the next local cluster of this process (and its processes) use 127.0.0.1 only.

    Ray turns a loopback ``_node_ip_address`` into the machine's routable address unless its
    single-machine mode is on; that mode is an environment variable read when ``ray`` is
    imported, which has happened by now (TorchRL imports it), hence the module attribute too.
    """
    os.environ[SINGLE_NODE_ENV] = "0"
    constants = getattr(getattr(ray, "_private", None), "ray_constants", None)
    if constants is not None and hasattr(constants, "ENABLE_RAY_CLUSTER"):
        constants.ENABLE_RAY_CLUSTER = False


def init_kwargs(cfg: RayConfig) -> dict[str, Any]:
    """The ``ray.init`` arguments for ``cfg`` (a local cluster listens on loopback only)."""
    kwargs: dict[str, Any] = {"namespace": cfg.namespace, "log_to_driver": cfg.log_to_driver}
    if cfg.address == "local":
        kwargs.update(address="local", num_cpus=cfg.num_cpus, include_dashboard=False,
                      _node_ip_address=LOOPBACK)
    else:
        kwargs["address"] = cfg.address
    return kwargs


@contextlib.contextmanager
def ray_runtime(cfg: RayConfig) -> Iterator[ModuleType]:
    """Ray connected to ``cfg``'s cluster for the duration of the block (yields ``ray``).

    Starts (``local``) or joins the cluster and shuts the connection down on the way out,
    errors and Ctrl-C included: the driver's actors and tasks end with it. When Ray is
    already initialised in this process, that runtime is used and left as it is.
    """
    ray = import_ray()
    if ray.is_initialized():
        yield ray
        return
    kwargs = init_kwargs(cfg)
    if cfg.address == "local":
        loopback_only(ray)
    try:
        ray.init(**kwargs)
    except ConnectionError as exc:
        raise ConnectionError(
            f"ray.address={cfg.address!r}: no Ray cluster there ({exc}); start one with "
            "`ray start --head` or use ray.address=local") from exc
    resources = ray.cluster_resources()
    log.info("ray: %s cluster with %s CPUs, %s nodes", cfg.address,
             int(resources.get("CPU", 0)), len(ray.nodes()))
    try:
        yield ray
    finally:
        ray.shutdown()


def ray_runtime_if(needed: bool, cfg: RayConfig) -> contextlib.AbstractContextManager[object]:
    """:func:`ray_runtime` when a run ``needed`` Ray (``collector=ray``, ``executor=ray``),
    else a context that does nothing (Ray is not even imported)."""
    return ray_runtime(cfg) if needed else contextlib.nullcontext()


def cluster_cpus() -> int:
    """CPUs of the connected cluster (at least 1)."""
    ray = import_ray()
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


__all__ = ["LOOPBACK", "RayConfig", "cluster_cpus", "import_ray", "init_kwargs", "loopback_only",
           "ray_runtime", "ray_runtime_if"]
