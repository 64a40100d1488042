"""``python -m panama.train``: the Hydra entry point for training (kept thin on purpose)."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig, OmegaConf


@hydra.main(version_base="1.3", config_path="pkg://panama.conf", config_name="config")
def main(cfg: DictConfig) -> None:
    print(OmegaConf.to_yaml(cfg, resolve=True))
    print("Training lands with the training issue; this prints the resolved config.")


if __name__ == "__main__":
    main()
