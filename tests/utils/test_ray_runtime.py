"""Which cluster a run joins: exact ``ray.init`` arguments, validation, and reuse of a runtime
that is already up (it is left running for whoever started it)."""

from __future__ import annotations

import pytest

from panama.utils.ray_runtime import LOOPBACK, RayConfig, cluster_cpus, init_kwargs, ray_runtime


def test_a_local_cluster_listens_on_loopback_only_and_joining_passes_the_address():
    assert init_kwargs(RayConfig(num_cpus=3)) == {
        "address": "local", "num_cpus": 3, "include_dashboard": False,
        "_node_ip_address": "127.0.0.1", "namespace": "panama", "log_to_driver": False}
    assert init_kwargs(RayConfig(address="auto", num_cpus=3, log_to_driver=True)) == {
        "address": "auto", "namespace": "panama", "log_to_driver": True}
    assert init_kwargs(RayConfig(address="ray://head:10001"))["address"] == "ray://head:10001"
    assert LOOPBACK == "127.0.0.1"


@pytest.mark.parametrize(("field", "value", "match"), [
    ("address", "", "ray.address must be"),
    ("num_cpus", 0, "ray.num_cpus"),
    ("log_to_driver", "yes", "ray.log_to_driver"),
])
def test_bad_ray_settings_name_the_field(field, value, match):
    with pytest.raises(ValueError, match=match):
        RayConfig(**{field: value})


def test_a_running_runtime_is_used_and_left_running(ray_cluster):
    node = ray_cluster.nodes()[0]
    assert node["NodeManagerAddress"] == "127.0.0.1" and node["Alive"]
    with ray_runtime(RayConfig(address="auto")) as ray:  # would fail: no `ray start` cluster
        assert ray is ray_cluster and cluster_cpus() == 2
    assert ray_cluster.is_initialized()
