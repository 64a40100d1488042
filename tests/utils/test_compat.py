"""panama.utils.compat: the supported ranges, the replay-extension refusal, the collectors'
version-independent weight sync, and no TorchRL deprecation warning from panama's own runs."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import torch
from packaging.requirements import Requirement
from packaging.version import Version

from panama.utils import compat

REPO = Path(__file__).resolve().parents[2]


def _project() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text())["project"]


@pytest.fixture
def no_extension(monkeypatch):
    """TorchRL's compiled segment trees fail to import, as with a mismatched torch build."""
    compat.replay_extension_error.cache_clear()
    monkeypatch.setitem(sys.modules, "torchrl._torchrl", None)  # the next import raises
    yield
    compat.replay_extension_error.cache_clear()


def test_supported_ranges_are_the_ones_pyproject_declares():
    declared = {r.name: str(r.specifier) for r in map(Requirement, _project()["dependencies"])}
    for name, spec in compat.SUPPORTED.items():
        assert str(Requirement(name + spec).specifier) == declared[name], name


def test_known_good_extra_pins_the_known_good_set_inside_the_ranges():
    pins = {r.name: str(r.specifier) for r in map(Requirement, _project()["optional-dependencies"]["known-good"])}
    assert pins == {name: f"=={v}" for name, v in compat.KNOWN_GOOD.items()}
    for name, version in compat.KNOWN_GOOD.items():
        assert Requirement(name + compat.SUPPORTED[name]).specifier.contains(version), name


def test_versions_are_the_installed_ones():
    found = compat.versions()
    assert Version(found["torch"]).base_version == Version(torch.__version__).base_version
    assert set(found) == set(compat.SUPPORTED)
    assert compat.describe_stack().startswith(f"torch {found['torch']}, torchrl ")


def test_the_extension_loads_on_this_install():
    compat.replay_extension_error.cache_clear()
    assert compat.replay_extension_error() is None
    compat.require_replay_extension()  # no error


def test_a_missing_extension_is_refused_with_found_and_needed_versions(no_extension):
    error = compat.replay_extension_error()
    assert error is not None and error.startswith(("ImportError", "ModuleNotFoundError"))
    with pytest.raises(compat.ReplayExtensionError) as info:
        compat.require_replay_extension()
    text = str(info.value)
    assert compat.describe_stack() in text  # found
    for name, spec in compat.SUPPORTED.items():  # needed
        assert f"{name}{spec}" in text
    assert "torchrl._torchrl" in text and error in text  # the loader's own error
    assert "pip install -e '.[known-good]'" in text and "torch==2.14.1" in text


def test_the_buffer_refuses_before_torchrl_fails_inside(no_extension, tmp_path: Path):
    from panama.training.buffer import BufferConfig, make_replay_buffer

    with pytest.raises(compat.ReplayExtensionError, match="does not load with the installed builds"):
        make_replay_buffer(BufferConfig(capacity=64), 8, scratch_dir=tmp_path)


def test_a_run_is_refused_before_it_touches_its_run_dir(no_extension, tmp_path: Path):
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    import panama.train  # noqa: F401  (registers the train_schema structured config)
    from panama.training import Trainer

    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        cfg = OmegaConf.to_object(compose(config_name="config", overrides=["experiment=smoke"]))
    with pytest.raises(compat.ReplayExtensionError):
        Trainer(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_multi_process_collectors_get_one_weight_sync_behaviour():
    policy = torch.nn.Linear(2, 2)
    kwargs = compat.weight_sync_kwargs(policy, {"frames_per_batch": 8})
    if compat.SCHEME_HAS_ATOMIC:  # TorchRL 0.15: explicit, non-atomic (0.14's behaviour)
        (scheme,) = kwargs["weight_sync_schemes"].values()
        assert isinstance(scheme, compat.SharedMemWeightSyncScheme) and scheme.atomic is False
    else:  # TorchRL 0.14: its default is already that scheme
        assert kwargs == {"frames_per_batch": 8}
    own = {"weight_sync_schemes": {"policy": object()}}
    assert compat.weight_sync_kwargs(policy, own) is own  # the caller's choice is kept
    assert compat.weight_sync_kwargs(None, {}) == {}  # a policy factory: TorchRL decides


def test_compat_collectors_are_torchrl_collectors():
    from torchrl import collectors

    assert issubclass(compat.MultiAsyncCollector, collectors.MultiAsyncCollector)
    assert issubclass(compat.MultiSyncCollector, collectors.MultiSyncCollector)
    assert issubclass(compat.Collector, collectors.Collector)


def test_collectors_keep_todays_env_transforms():
    assert compat.collector_kwargs({}) == {"auto_register_policy_transforms": False}
    assert compat.collector_kwargs({"auto_register_policy_transforms": True}) == {
        "auto_register_policy_transforms": True}


def test_importing_panama_prints_no_torchrl_deprecation():
    code = "import panama.train, panama.training, panama.evaluate, panama.export, panama.evaluation"
    proc = subprocess.run([sys.executable, "-W", "default", "-c", code], capture_output=True,
                          text=True, timeout=120, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert not torchrl_warnings(proc.stderr), proc.stderr[-2000:]


def torchrl_warnings(stderr: str) -> list[str]:
    """The deprecation/future warnings in ``stderr`` that TorchRL or tensordict raised."""
    return [
        line for line in stderr.splitlines()
        if ("DeprecationWarning" in line or "FutureWarning" in line)
        and any(word in line for word in ("torchrl", "tensordict", "WeightUpdater", "WeightSync"))
    ]


def test_torchrl_warnings_finds_what_torchrl_prints():
    text = ("<frozen abc>:106: DeprecationWarning: Creating VanillaWeightUpdater which inherits "
            "from WeightUpdaterBase is deprecated.\n.../torchrl/collectors/_multi_base.py:1447: "
            "FutureWarning: SharedMemWeightSyncScheme was created without `atomic`.\nother line")
    assert len(torchrl_warnings(text)) == 2
    assert torchrl_warnings("UserWarning: torchrl says hello") == []


def _train(tmp_path: Path, *overrides: str) -> str:
    """``python -W default -m panama.train`` (every DeprecationWarning shown); its output."""
    env = {**os.environ, "WANDB_MODE": "offline", "MPLBACKEND": "Agg", "HYDRA_FULL_ERROR": "1"}
    cmd = [sys.executable, "-W", "default", "-m", "panama.train", *overrides]
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return proc.stdout + proc.stderr


def test_smoke_run_and_its_resume_print_no_torchrl_deprecation(tmp_path: Path):
    from panama.training.checkpoint import load_checkpoint

    first, second = tmp_path / "a", tmp_path / "b"
    out = _train(tmp_path, "experiment=smoke", "total_agent_steps=256", f"hydra.run.dir={first}")
    assert not torchrl_warnings(out), torchrl_warnings(out)
    out = _train(tmp_path, "experiment=smoke", f"resume={first}", "total_agent_steps=512",
                 f"hydra.run.dir={second}")
    assert not torchrl_warnings(out), torchrl_warnings(out)
    before, after = load_checkpoint(first)["state"], load_checkpoint(second)["state"]
    assert after["agent_steps"] >= 512 > before["agent_steps"]
    assert after["updates"] > before["updates"]
