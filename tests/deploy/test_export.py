"""ONNX export round trip: the exported file gives the torch policy's Q-values and actions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

pytest.importorskip("onnxruntime")
pytest.importorskip("onnxscript")

from panama import keys
from panama.deploy import OnnxPolicy, export_onnx
from panama.env import EnvConfig, PanamaEnv
from panama.models import QNetConfig, build_qnet
from panama.training import load_policy
from panama.training.checkpoint import model_payload, observation_shape


def test_exported_policy_matches_torch_on_recorded_observations(tmp_path: Path):
    env_cfg = EnvConfig(map="random-32-32-10", num_agents=6, fov_radius=4, seed=3)
    torch.manual_seed(0)
    qnet = build_qnet(QNetConfig(), observation_shape(env_cfg))
    ckpt = tmp_path / "policy.pt"
    torch.save({**model_payload(QNetConfig(), env_cfg), "model": qnet.state_dict()}, ckpt)
    onnx_file = export_onnx(ckpt, tmp_path / "policy.onnx")

    # record observations the way a rollout sees them: several steps of a random policy
    env = PanamaEnv(env_cfg, batch_size=[3], seed=5)
    td = env.reset()
    spatial, vector = [], []
    gen = torch.Generator().manual_seed(1)
    for _ in range(5):
        spatial.append(td.get(keys.SPATIAL).reshape(-1, *observation_shape(env_cfg).spatial))
        vector.append(td.get(keys.VECTOR).reshape(-1, observation_shape(env_cfg).vector))
        td.set(keys.ACTION, torch.randint(0, 5, (3, 6), generator=gen))
        td = env.step(td).get("next")
    s, v = torch.cat(spatial), torch.cat(vector)  # (90, 4, 9, 9), (90, D)

    policy, _ = load_policy(ckpt)
    from tensordict import TensorDict

    obs = TensorDict({"agents": {"observation": {"spatial": s, "vector": v}}}, batch_size=[])
    with torch.no_grad():
        out = policy(obs)
    torch_q = out.get(("agents", "action_value")).numpy()
    torch_action = out.get(keys.ACTION).numpy()

    runner = OnnxPolicy(onnx_file)
    q = runner.q_values(s.numpy(), v.numpy())
    np.testing.assert_allclose(q, torch_q, atol=1e-4, rtol=1e-4)
    np.testing.assert_array_equal(runner.act(s.numpy(), v.numpy()), torch_action)
    single = runner.act(s[0].numpy(), v[0].numpy())  # one robot, unbatched observation
    np.testing.assert_array_equal(single, torch_action[:1])
    cold = runner.act(s.numpy(), v.numpy(), temperature=1e-6, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(cold, torch_action)
    drawn = [runner.act(s.numpy(), v.numpy(), 1.0, np.random.default_rng(k)) for k in (0, 0, 1)]
    np.testing.assert_array_equal(drawn[0], drawn[1])  # the rng replays the draws
    assert drawn[0].shape == (90,) and set(np.unique(drawn[0])) <= set(range(5))
    assert not np.array_equal(drawn[0], drawn[2])
    assert runner.env_config["num_agents"] == 6 and runner.env_config["fov_radius"] == 4
    assert runner.actions == ["stay", "up", "down", "left", "right"]
    with pytest.raises(ValueError, match="expects"):
        runner.q_values(np.zeros((1, 4, 5, 5)), v[:1].numpy())
