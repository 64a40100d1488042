"""``python -m panama.imitate``: the Hydra entry point of the imitation recipe.

Examples:
    python -m panama.imitate                                   # the scale recipe (conf/imitate.yaml)
    python -m panama.imitate rounds=1 updates=2000             # labels from resets, a short fit
    python -m panama.imitate hydra.run.dir=/work/runs/im-1     # pick the run dir; rerun to resume

Rerunning with the same run dir continues where the run stopped (``state.pt`` and the label
cache); ``round<r>.pt`` in the run dir are policy checkpoints for ``panama.evaluate``.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from panama.training.imitation.run import ImitationConfig

ConfigStore.instance().store(name="imitate_schema", node=ImitationConfig)


@hydra.main(version_base="1.3", config_path="pkg://panama.conf", config_name="imitate")
def main(cfg: DictConfig) -> None:
    from panama.training.imitation.run import run_imitation
    from panama.training.progress import RunProgress

    config = OmegaConf.to_object(cfg)
    assert isinstance(config, ImitationConfig)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    records = run_imitation(config, run_dir, RunProgress(bars=True),
                            resolved_yaml=OmegaConf.to_yaml(cfg, resolve=True))
    logging.getLogger("panama.imitate").info("%d round(s) done in %s", len(records), run_dir)


if __name__ == "__main__":
    main()
