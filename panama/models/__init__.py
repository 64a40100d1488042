"""D-Robot's policy: the shared dual-stream Q-network and its TensorDict wrappers.

Importing this package pulls in torch/tensordict/torchrl only (no hydra, wandb or matplotlib).
"""

from panama.models.policy import (
    ACTION_VALUE,
    CHOSEN_ACTION_VALUE,
    MODELS,
    ObservationShape,
    build_qnet,
    make_exploration,
    make_qvalue_policy,
)
from panama.models.qnet import DualStreamQNet, QNetConfig
from panama.models.sampling import SampledPolicy, sample_actions

__all__ = [
    "ACTION_VALUE",
    "CHOSEN_ACTION_VALUE",
    "MODELS",
    "DualStreamQNet",
    "ObservationShape",
    "QNetConfig",
    "SampledPolicy",
    "build_qnet",
    "make_exploration",
    "make_qvalue_policy",
    "sample_actions",
]
