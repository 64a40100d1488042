"""``python -m panama.train``: the Hydra entry point for training (the only module touching Hydra).

Examples:
    python -m panama.train                                  # full curriculum, CPU, offline logs
    python -m panama.train experiment=smoke                 # tiny end-to-end run
    python -m panama.train collector=sync optim.lr=3e-4     # pick a group option, override a value
    python -m panama.train -m optim.lr=1e-4,3e-4 seed=0,1   # multirun sweep
    python -m panama.train resume=outputs/<date>/<time>     # continue a run
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from panama.training.config import TrainConfig


def register_configs() -> None:
    """The typed schema every YAML option is merged into (config.yaml selects it first)."""
    ConfigStore.instance().store(name="train_schema", node=TrainConfig)


register_configs()


@hydra.main(version_base="1.3", config_path="pkg://panama.conf", config_name="config")
def main(cfg: DictConfig) -> None:
    from panama.training import train
    from panama.training.liveness import WorkerFailure

    config = OmegaConf.to_object(cfg)  # a TrainConfig with nested dataclasses (validated)
    assert isinstance(config, TrainConfig)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        train(config, run_dir, resolved_yaml=OmegaConf.to_yaml(cfg, resolve=True))
    except WorkerFailure as exc:  # the message says what died and how to resume: no traceback
        logging.getLogger("panama.train").error("%s", exc)
        raise SystemExit(1) from None


if __name__ == "__main__":
    main()
