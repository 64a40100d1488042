"""Imitation at scale: compact labels round-trip exactly, the loss is what it says, labels are
the planner's actions in the env's own observations, cached by content, and a run resumes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from panama import keys as K
from panama.env import EnvConfig
from panama.models import QNetConfig, build_qnet
from panama.training.checkpoint import load_policy
from panama.training.dqfd.demos import expert_rollouts
from panama.training.imitation.collect import collect_labels
from panama.training.imitation.dataset import LabelledStates
from panama.training.imitation.fit import FitConfig, agreement, fit, imitation_loss, make_optimizer
from panama.training.imitation.run import ImitationConfig, run_imitation
from panama.training.imitation.sources import SourceConfig
from panama.training.transitions import MASK

REPO = Path(__file__).resolve().parents[2]
SMALL_MODEL = QNetConfig(conv_channels=[8], conv_strides=[2], vector_hidden=[16], head_hidden=[16])
BASE = EnvConfig(map="empty-8-8", num_agents=2, fov_radius=2, waypoints=2, map_pool_size=2)


def _rollout(e: int, t: int, n: int, v: int, d: int, seed: int = 0, c: int = 4) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    spatial = torch.randint(0, 2, (e, t, n, c, v, v), generator=g).float()
    spatial[..., 3:, :, :] = torch.rand((e, t, n, c - 3, v, v), generator=g)
    return TensorDict({
        K.SPATIAL: spatial,
        K.VECTOR: torch.rand((e, t, n, d), generator=g) * 2 - 1,
        K.ACTION: torch.randint(0, 5, (e, t, n), generator=g),
        MASK: torch.arange(t)[None].expand(e, t) < torch.tensor([[t], [t - 2]][:e]),
    }, batch_size=[e, t])


def test_labels_round_trip_flags_exactly_and_keep_only_existing_steps(tmp_path: Path):
    roll = _rollout(2, 5, 3, 5, 7)
    labels = LabelledStates.from_rollout(roll)
    assert len(labels) == (5 + 3) * 3  # rows' existing steps x agents
    mask = roll[MASK]
    spatial, vector, action = labels.decode(np.arange(len(labels)))
    want = roll[K.SPATIAL][mask].reshape(-1, 4, 5, 5)
    assert torch.equal(spatial[:, :3], want[:, :3])  # bit-packed: exact
    assert (spatial[:, 3] - want[:, 3]).abs().max() <= 1 / 510 + 1e-7
    assert torch.allclose(vector, roll[K.VECTOR][mask].reshape(-1, 7), atol=1e-3)
    assert torch.equal(action, roll[K.ACTION][mask].reshape(-1))
    labels.save(tmp_path / "a.npz")
    again = LabelledStates.load(tmp_path / "a.npz")
    for f in ("bits", "sinr", "vector", "action"):
        assert np.array_equal(getattr(again, f), getattr(labels, f))
    both = LabelledStates.concat([labels, again.take(np.array([0, 1]))])
    assert len(both) == len(labels) + 2 and np.array_equal(both.action[-2:], labels.action[:2])


def test_labels_keep_the_cost_to_go_channel_and_read_files_without_it(tmp_path: Path):
    roll = _rollout(2, 4, 3, 5, 7, c=5)
    labels = LabelledStates.from_rollout(roll)
    spatial, _, _ = labels.decode(np.arange(len(labels)))
    want = roll[K.SPATIAL][roll[MASK]].reshape(-1, 5, 5, 5)
    assert spatial.shape == want.shape and torch.equal(spatial[:, :3], want[:, :3])
    assert (spatial[:, 3:] - want[:, 3:]).abs().max() <= 1 / 510 + 1e-7
    old = LabelledStates.from_rollout(_rollout(2, 4, 3, 5, 7))
    np.savez(tmp_path / "old.npz", bits=old.bits, sinr=old.sinr[:, 0], vector=old.vector,
             action=old.action, view=np.int64(5))  # the layout before the fifth channel
    back = LabelledStates.load(tmp_path / "old.npz")
    assert back.sinr.shape == (len(old), 1, 5, 5)
    assert torch.equal(back.decode(np.arange(3))[0], old.decode(np.arange(3))[0])


def test_labels_refuse_non_flag_channels_other_views_and_bad_files(tmp_path: Path):
    roll = _rollout(2, 3, 2, 5, 7)
    roll[K.SPATIAL][0, 0, 0, 1, 0, 0] = 0.5
    with pytest.raises(ValueError, match="channels 0-2 of the view must be 0/1 flags"):
        LabelledStates.from_rollout(roll)
    with pytest.raises(ValueError, match=r"different views \[5, 7\]"):
        LabelledStates.concat([LabelledStates.empty(5, 7), LabelledStates.empty(7, 7)])
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=r"bad\.npz: not a labelled-states file"):
        LabelledStates.load(tmp_path / "bad.npz")


def test_loss_is_cross_entropy_plus_the_weighted_margin():
    logits = torch.tensor([[0.0, 1.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0, 0.0]])
    action = torch.tensor([0, 0])
    ce = F.cross_entropy(logits, action)
    assert torch.allclose(imitation_loss(logits, action, FitConfig()), ce)
    # row 0: max(0, 1 + 0.8, 0.8, 0.8, 0.8) - 0 = 1.8; row 1: max(2, 0.8, ...) - 2 = 0
    got = imitation_loss(logits, action, FitConfig(margin=0.8, margin_weight=0.5))
    assert torch.allclose(got, ce + 0.5 * 0.9)


def test_fit_learns_a_rule_the_labels_follow():
    """The expert's action is the sign pattern of vector[0]: a fit must reach it exactly."""
    rng = np.random.default_rng(0)
    m, v = 512, 5
    vector = rng.uniform(-1, 1, (m, 7)).astype(np.float16)
    action = np.where(vector[:, 0] > 0, 1, 3).astype(np.uint8)
    empty = LabelledStates.empty(v, 7)
    data = LabelledStates(np.zeros((m, empty.bits.shape[1]), np.uint8),
                          np.zeros((m, v, v), np.uint8), vector, action, v)
    torch.manual_seed(0)
    qnet = build_qnet(SMALL_MODEL, BASE.observation_shape)
    cfg = FitConfig(batch_size=128, lr=3e-3, precision="fp32")
    before = agreement(qnet, data, np.arange(m), precision="fp32")["agreement"]
    fit(qnet, make_optimizer(qnet, cfg), data, np.arange(m), 300, cfg, rng)
    got = agreement(qnet, data, np.arange(m), precision="fp32")
    assert before < 0.9 and got["agreement"] >= 0.99 and got["agreement_moving"] >= 0.99


def test_labels_are_the_planners_actions_in_the_envs_observations_and_are_cached(tmp_path):
    src = SourceConfig("empty-8-8", 3, max_steps=20, episodes=4)
    labels, stats = collect_labels(src, BASE, 4, seed=5, planner="pibt", cache=tmp_path)
    roll, rstats = expert_rollouts(src.env_config(BASE, 5), "pibt", 4, 5, 0.1)
    assert stats["labels"] == len(labels) == rstats["transitions"] and stats["cached"] == 0.0
    mask = roll[MASK]
    assert np.array_equal(labels.action, roll[K.ACTION][mask].reshape(-1).numpy())
    spatial, _, _ = labels.decode(np.arange(len(labels)))
    assert torch.equal(spatial[:, :3], roll[K.SPATIAL][mask].reshape(-1, 4, 5, 5)[:, :3])
    again, stats2 = collect_labels(src, BASE, 4, seed=5, planner="pibt", cache=tmp_path)
    assert stats2["cached"] == 1.0 and np.array_equal(again.bits, labels.bits)
    collect_labels(src, BASE, 4, seed=6, planner="pibt", cache=tmp_path)
    assert len(list(tmp_path.glob("empty-8-8-n3-*.npz"))) == 2  # another seed, another file


def test_aggregation_labels_start_where_the_shielded_policy_left_the_instance(tmp_path):
    src = SourceConfig("empty-8-8", 3, max_steps=20)
    policy, _ = load_policy(_tiny_run(tmp_path) / "round0.pt")
    _, stats = expert_rollouts(src.env_config(BASE, 3), "pibt", 6, 3, 0.1,
                               start_policy=policy, start_shield=True)
    assert stats["episodes"] == 6 and stats["recovery_starts"] > 0  # some start mid-episode
    labels, lstats = collect_labels(src, BASE, 6, 3, "pibt", start_policy=policy, shield=True)
    assert len(labels) == stats["transitions"] == lstats["labels"]


def test_sampled_aggregation_labels_have_their_own_cache_entry(tmp_path):
    from panama.models.sampling import SampledPolicy
    from panama.training.imitation.collect import weights_digest

    src = SourceConfig("empty-8-8", 3, max_steps=20)
    policy, _ = load_policy(_tiny_run(tmp_path) / "round0.pt")
    digests = {weights_digest(p) for p in (policy, SampledPolicy(policy, 1.5),
                                           SampledPolicy(policy, 1.0))}
    assert len(digests) == 3  # greedy and each temperature name different label files
    cache = tmp_path / "labels"
    for start in (policy, SampledPolicy(policy, 1.5, seed=3)):
        collect_labels(src, BASE, 4, 3, "pibt", start_policy=start, shield=False, cache=cache)
    assert len(list(cache.glob("*.npz"))) == 2


def _tiny_cfg(tmp_path: Path, rounds: int) -> ImitationConfig:
    return ImitationConfig(
        init_from=None, model=SMALL_MODEL, env=BASE, planner="pibt", rounds=rounds, updates=6,
        checkpoint_updates=4, eval_episodes=2, holdout_labels=20, cache_dir=str(tmp_path / "c"),
        fit=FitConfig(batch_size=32, precision="fp32"),
        sources=[SourceConfig("empty-8-8", 2, max_steps=20, episodes=4, aggregate_episodes=2),
                 SourceConfig("empty-8-8", 3, max_steps=20, episodes=4, aggregate_episodes=0)],
    )


def _tiny_run(tmp_path: Path) -> Path:
    run = tmp_path / "run"
    if not (run / "round0.pt").exists():
        run_imitation(_tiny_cfg(tmp_path, 1), run)
    return run


def test_a_run_writes_rounds_and_resumes_without_redoing_a_finished_round(tmp_path: Path):
    run = _tiny_run(tmp_path)
    first = (run / "round0.pt").read_bytes()
    records = run_imitation(_tiny_cfg(tmp_path, 3), run)  # two more rounds on the same dir
    assert [r["round"] for r in records] == [0, 1, 2]
    assert (run / "round0.pt").read_bytes() == first  # round 0 was not fitted again
    lines = [json.loads(x) for x in (run / "rounds.jsonl").read_text().splitlines()]
    assert [r["round"] for r in lines] == [0, 1, 2]
    starts = [r["labels_report"]["empty-8-8-n2"]["start"] for r in lines]
    assert starts == ["reset", "shield", "raw"]  # the default aggregation: shielded, then raw
    assert len(list((tmp_path / "c").glob("empty-8-8-n2-*.npz"))) == 3
    assert set(lines[1]["labels_report"]) == {"empty-8-8-n2"}  # the other source adds none
    assert lines[1]["labels"] > lines[0]["labels"]
    assert set(lines[1]["eval"]["empty-8-8-n3"]) >= {"raw_success", "sample_success",
                                                      "shield_success"}
    _, env_cfg = load_policy(run / "round1.pt")
    assert env_cfg.observation_shape == BASE.observation_shape
    assert torch.load(run / "state.pt", weights_only=False)["progress"] == {"round": 3, "done": 0}


def test_config_refuses_no_sources_and_unknown_planners():
    with pytest.raises(ValueError, match=r"imitation\.sources is empty"):
        ImitationConfig(sources=[])
    with pytest.raises(ValueError, match=r"imitation\.planner: unknown planner 'lacma'"):
        ImitationConfig(planner="lacma", sources=[SourceConfig("empty-8-8", 2)])
    with pytest.raises(ValueError, match=r"imitation\.aggregation: each entry must be one of"):
        ImitationConfig(aggregation=["shielded"], sources=[SourceConfig("empty-8-8", 2)])
    with pytest.raises(ValueError, match="uniform_fraction"):
        SourceConfig("empty-8-8", 2, uniform_fraction=2.0)


def test_cli_runs_a_round_and_prints_where(tmp_path: Path):
    out = subprocess.run(
        [sys.executable, "-m", "panama.imitate", "init_from=null", "planner=pibt", "rounds=1",
         "updates=3", "eval_episodes=1", "model.conv_channels=[8]", "model.conv_strides=[2]",
         "env.fov_radius=2", "fit.batch_size=16", f"cache_dir={tmp_path / 'c'}",
         "sources=[{map: empty-8-8, num_agents: 2, max_steps: 20, episodes: 2}]",
         f"hydra.run.dir={tmp_path / 'run'}"],
        cwd=REPO, capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert (tmp_path / "run" / "round0.pt").is_file()
    assert "1 round(s) done" in out.stdout + out.stderr
    load_policy(tmp_path / "run" / "round0.pt")


def test_a_run_killed_mid_round_continues_from_its_last_checkpoint(tmp_path: Path, monkeypatch):
    import panama.training.imitation.run as run_mod

    real, calls = run_mod.fit, []

    def dies_on_the_second_chunk(*args, **kwargs):
        calls.append(args[4])  # updates of this chunk
        if len(calls) == 2:
            raise KeyboardInterrupt  # as Ctrl-C or a kill would stop it
        return real(*args, **kwargs)

    monkeypatch.setattr(run_mod, "fit", dies_on_the_second_chunk)
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_imitation(_tiny_cfg(tmp_path, 1), run)
    assert torch.load(run / "state.pt", weights_only=False)["progress"] == {"round": 0, "done": 4}
    assert not (run / "round0.pt").exists()
    steps = []

    def counts(*args, **kwargs):
        steps.append(args[4])
        return real(*args, **kwargs)

    monkeypatch.setattr(run_mod, "fit", counts)
    records = run_imitation(_tiny_cfg(tmp_path, 1), run)
    assert [r["round"] for r in records] == [0] and (run / "round0.pt").is_file()
    assert steps == [2]  # the 6 steps of the round less the 4 checkpointed before the kill


def test_best_round_counts_sampled_success_where_every_round_has_it():
    from panama.training.imitation.run import best_round

    def rec(r: int, shield: float, sample: float | None, soc: float = 100.0) -> dict:
        m = {"shield_success": shield, "shield_sum_of_costs": soc}
        if sample is not None:
            m["sample_success"] = sample
        return {"round": r, "eval": {"a": m, "b": dict(m)}}

    # shielded alone prefers round 0; with sampling counted alike, round 1
    assert best_round([rec(0, 0.9, 0.1), rec(1, 0.8, 0.5)]) == 1
    assert best_round([rec(0, 0.9, None), rec(1, 0.8, 0.5)]) == 0  # round 0 lacks it
    assert best_round([rec(0, 0.9, 0.5, 120.0), rec(1, 0.9, 0.5, 100.0)]) == 1  # then cost
    with pytest.raises(ValueError, match="no finished round"):
        best_round([])
