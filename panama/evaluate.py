"""``python -m panama.evaluate``: the Hydra entry point for evaluation (kept thin on purpose).

Examples:
    python -m panama.evaluate policies=[lacam,pibt] scenarios=../shared/movingai/scen \
        agents=[8,16,32] time_limit_s=10
    python -m panama.evaluate policy=random instances.family=random-32-32-10 instances.count=25

Everything (results.csv, summary.md, paths.npz, plots/, animations/) goes to Hydra's run dir
(or ``out_dir=``). The options are the fields of ``panama.evaluation.config.EvalConfig``.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from panama.evaluation.config import EvalConfig

ConfigStore.instance().store(name="evaluate_schema", node=EvalConfig)
log = logging.getLogger("panama.evaluate")


@hydra.main(version_base="1.3", config_path="pkg://panama.conf", config_name="evaluate")
def main(cfg: DictConfig) -> None:
    from panama.evaluation.runner import run_evaluation

    config: EvalConfig = OmegaConf.to_object(cfg)  # type: ignore[assignment]
    out_dir = Path(config.out_dir or HydraConfig.get().runtime.output_dir)
    run = run_evaluation(config, out_dir)
    print(run.files["summary"].read_text())
    print(f"results: {out_dir}")


if __name__ == "__main__":
    main()
