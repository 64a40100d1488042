"""An evaluation drops and mismatches nothing without a word: agent counts no scenario serves
are refused or listed as skipped, a scenario runs only on the map it names, error rows are never
valid and a run of nothing but errors fails, and bad settings name themselves."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import panama.evaluate  # noqa: F401  (registers the evaluate_schema structured config)
import panama.evaluation.runner as runner
from panama.env import EnvConfig, PanamaEnv
from panama.evaluation.config import EvalConfig
from panama.evaluation.instances import scenario_instances
from panama.evaluation.reports import read_csv
from panama.evaluation.runner import EvaluationFailed, run_evaluation
from panama.maps import MapFormatError, empty_map, save_map

QUIET = {"progress": False, "plots": False, "animations": 0, "link_metrics": False,
         "save_paths": False, "max_steps": 40}
SCEN = ("version 1\n"
        "0\tm.map\t8\t8\t0\t0\t7\t7\t1\n"
        "0\tm.map\t8\t8\t1\t0\t6\t7\t1\n"
        "0\tm.map\t8\t8\t2\t0\t5\t7\t1\n")  # 3 agents; x (col) before y (row)


@pytest.fixture
def scen(tmp_path: Path) -> Path:
    save_map(empty_map(8, 8), tmp_path / "m.map")
    (tmp_path / "s.scen").write_text(SCEN)
    return tmp_path / "s.scen"


# ------------------------------------------------------------------- agent counts not served
def test_an_agent_count_no_scenario_serves_is_listed_as_skipped(scen: Path, tmp_path: Path,
                                                                 caplog):
    cfg = EvalConfig(policies=["pibt"], scenarios=[str(scen)], agents=[2, 8], **QUIET)
    with caplog.at_level(logging.WARNING, "panama.evaluation.runner"):
        run = run_evaluation(cfg, tmp_path / "out")
    note = ("skipped agents=[8]: no scenario has 8 agents (agents=[2, 8]; scenarios: s.scen: "
            "3 agents)")
    assert note in [r.message for r in caplog.records]
    assert f"**{note}**" in (tmp_path / "out" / "summary.md").read_text()
    assert {r.agents for r in run.rows} == {2}


def test_only_unserved_counts_are_refused_naming_the_scenarios(scen: Path, tmp_path: Path):
    cfg = EvalConfig(policies=["pibt"], scenarios=[str(scen)], agents=[8, 9], **QUIET)
    with pytest.raises(ValueError) as err:
        run_evaluation(cfg, tmp_path / "out")
    assert str(err.value) == ("no instances: no scenario has 8 or 9 agents (agents=[8, 9]; "
                              "scenarios: s.scen: 3 agents)")


# ------------------------------------------------------------------------ the scenario's map
def test_a_scenario_runs_only_on_the_map_it_names(scen: Path, tmp_path: Path):
    other = tmp_path / "other.map"
    save_map(empty_map(8, 8), other)
    expected = (rf"s\.scen:2: the scenario is for map 'm\.map', but map={other} is 'other\.map': "
                r"give the map it names \(map=<path to m\.map> or a folder holding it\), or fix "
                r"the scenario's map column")
    with pytest.raises(MapFormatError, match=expected):
        scenario_instances([scen], [2], map_path=str(other))
    scenario_instances([scen], [2], map_path=str(tmp_path))  # a folder holding m.map is fine
    with pytest.raises(MapFormatError, match=r"s\.scen:2: the scenario is for map 'm\.map', but "
                                             rf"EnvConfig\.map={other} is 'other\.map'"):
        PanamaEnv(EnvConfig(map=str(other), scenario=str(scen), num_agents=2))
    PanamaEnv(EnvConfig(map=str(tmp_path / "m.map"), scenario=str(scen), num_agents=2))


# ------------------------------------------------------------------------ errors and devices
def test_error_rows_are_invalid_and_a_run_of_only_errors_fails(tmp_path: Path, monkeypatch):
    """The issue's ``policies=[random] device=bogus``, with the up-front device check switched
    off so the rollout itself fails: the rows are errors, never valid, and the run raises."""
    monkeypatch.setattr(runner, "require_device", lambda where, value: value)
    cfg = EvalConfig(policies=["random"], instances={"family": "empty-8-8", "count": 2},
                     agents=[2], device="bogus", **QUIET)
    with pytest.raises(EvaluationFailed) as err:
        run_evaluation(cfg, tmp_path / "out")
    assert str(err.value).startswith("all 2 run(s) ended with an error, e.g. policy=random "
                                     "instance=empty-8-8-gen-0/n2 seed=0: RuntimeError: ")
    assert str(err.value).endswith(f"(results.csv and summary.md in {tmp_path / 'out'})")
    rows = read_csv(tmp_path / "out" / "results.csv")
    assert [(r.valid, r.solved, bool(r.error)) for r in rows] == [(False, False, True)] * 2
    assert ("validation: 0/2 solutions valid; 0 invalid solution(s) counted as failures; 2 "
            "run(s) ended with an error (see the error column)") in (
        tmp_path / "out" / "summary.md").read_text()


def test_the_device_setting_is_checked_before_any_job(tmp_path: Path):
    cfg = EvalConfig(policies=["random"], instances={"family": "empty-8-8", "count": 1},
                     agents=[2], device="bogus", **QUIET)
    with pytest.raises(ValueError) as err:
        run_evaluation(cfg, tmp_path / "out")
    assert str(err.value) == ("device must be a torch device: cpu, cuda, cuda:<index> or mps; "
                              "got 'bogus'")
    assert not (tmp_path / "out").exists()
    if not torch.cuda.is_available():
        cfg = EvalConfig(policies=["random"], instances={"family": "empty-8-8", "count": 1},
                         agents=[2], device="cuda", **QUIET)
        with pytest.raises(ValueError, match=r"^device='cuda': no CUDA GPU is available on this "
                                             r"machine \(torch.cuda.is_available\(\) is False\); "
                                             r"use device=cpu$"):
            run_evaluation(cfg, tmp_path / "out")


@pytest.mark.parametrize(("override", "message"), [
    ("agents=[abc]", "agents must be an integer or a list of integers, got 'abc' (in "
                     "agents=['abc'])"),
    ("agents=[2,1.5]", "agents must be an integer or a list of integers, got 1.5 (in "
                       "agents=[2, 1.5])"),
    ("seeds=[x]", "seeds must be an integer or a list of integers, got 'x' (in seeds=['x'])"),
])
def test_agent_counts_and_seeds_that_are_no_integers_name_the_setting(override, message):
    with initialize_config_module(config_module="panama.conf", version_base="1.3"), \
            pytest.raises(ValueError) as err:
        OmegaConf.to_object(compose(config_name="evaluate", overrides=[override]))
    assert message in str(err.value)
