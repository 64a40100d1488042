"""TensorDict wrappers around the Q-network: greedy Q-value policy and its epsilon-greedy actor.

``make_qvalue_policy`` reads the agents' observations and writes per-agent action values and the
greedy action; ``make_exploration`` appends an :class:`~torchrl.modules.EGreedyModule` whose spec
has an empty shape, so it expands to whatever ``(*B, N)`` action shape it meets (N-agnostic).
"""

from __future__ import annotations

from collections.abc import Callable

from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Categorical
from torchrl.modules import EGreedyModule, QValueModule

from panama import keys as K
from panama.keys import ACTION_VALUE, CHOSEN_ACTION_VALUE, ObservationShape
from panama.models.qnet import DualStreamQNet, QNetConfig

# Networks by ``model.name``; each builder takes (cfg, spatial_shape, vector_dim).
MODELS: dict[str, Callable[[QNetConfig, tuple[int, int, int], int], nn.Module]] = {
    "dual_stream": DualStreamQNet,
}


def build_qnet(cfg: QNetConfig, obs: ObservationShape) -> nn.Module:
    """The plain Q-network named by ``cfg.name`` for observations of shape ``obs``."""
    if cfg.name not in MODELS:
        raise KeyError(f"unknown model {cfg.name!r}; known: {sorted(MODELS)}")
    c, v, w = (int(x) for x in obs.spatial)
    return MODELS[cfg.name](cfg, (c, v, w), int(obs.vector))


def make_qvalue_policy(qnet: nn.Module, num_actions: int = 5) -> TensorDictSequential:
    """Greedy policy: observations -> ``("agents", "action_value")`` -> argmax ``("agents", "action")``.

    This is also the value network DQNLoss differentiates (it reads ``action_value``).
    """
    module = TensorDictModule(qnet, in_keys=[K.SPATIAL, K.VECTOR], out_keys=[ACTION_VALUE])
    qvalue = QValueModule(
        action_space="categorical",
        action_value_key=ACTION_VALUE,
        out_keys=[K.ACTION, ACTION_VALUE, CHOSEN_ACTION_VALUE],
        spec=Categorical(num_actions, shape=()),
    )
    return TensorDictSequential(module, qvalue)


def make_exploration(
    policy: TensorDictSequential,
    eps_init: float = 1.0,
    eps_end: float = 0.1,
    annealing_num_steps: int = 5_000_000,
    num_actions: int = 5,
) -> tuple[TensorDictSequential, EGreedyModule]:
    """Epsilon-greedy actor around ``policy``; returns (actor, the EGreedyModule).

    The learner sets ``egreedy.eps`` from its agent-step counter (see
    ``panama.training.schedules``); the value travels to collector workers as a buffer of the
    module together with the weights.
    """
    egreedy = EGreedyModule(
        spec=Categorical(num_actions, shape=()),
        eps_init=float(eps_init),
        eps_end=float(eps_end),
        annealing_num_steps=int(annealing_num_steps),
        action_key=K.ACTION,
    )
    return TensorDictSequential(policy, egreedy), egreedy


__all__ = ["ACTION_VALUE", "CHOSEN_ACTION_VALUE", "MODELS", "ObservationShape", "build_qnet",
           "make_exploration", "make_qvalue_policy"]
