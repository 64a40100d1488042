"""Training: replay, Double-DQN loss, collectors, curriculum, checkpoints, logging, the loop.

``train(cfg, run_dir)`` runs a :class:`TrainConfig`; ``load_policy(path)`` turns a checkpoint
into a greedy policy plus the env config it was trained on (for evaluation).
"""

from panama.training.checkpoint import load_policy
from panama.training.config import CONFIG_GROUPS, TrainConfig
from panama.training.run_state import TrainState
from panama.training.trainer import Trainer, train

__all__ = ["CONFIG_GROUPS", "TrainConfig", "TrainState", "Trainer", "load_policy", "train"]
