"""The env's TensorDict contract: every key name, and the observation shapes, in one place.

Everything that writes or reads a PANAMA TensorDict (the env, the models, the collector, the
replay buffer, the evaluation) spells keys through these constants and derives observation sizes
through :func:`observation_shape`, so a renamed key or a new channel is one edit. This module
imports nothing heavy (no torch, numba or ``panama.env``): a script or a worker can read the
contract without building an env.

Shapes use ``*B`` for the env's batch size and ``N`` for the number of agents.
"""

from __future__ import annotations

from dataclasses import dataclass

Key = str | tuple[str, ...]

AGENTS = "agents"  # the MARL group (TorchRL convention); group_map = {"agents": [...]}
NEXT = "next"  # TorchRL: the step's result, (*B, ...) below it
RESET = "_reset"  # TorchRL: (*B, 1) bool mask of the envs a partial reset restarts

# Observations, (*B, N, ...)
OBSERVATION = (AGENTS, "observation")
SPATIAL = (*OBSERVATION, "spatial")  # float32 (*B, N, C, V, V), see ObservationShape
VECTOR = (*OBSERVATION, "vector")  # float32 (*B, N, 3 + 2k)
# Written by the layout transforms (panama.env.layouts), in place of SPATIAL (and VECTOR)
FLAT = (*OBSERVATION, "flat")  # float32 (*B, N, C*V*V + 3 + 2k): SPATIAL flattened, then VECTOR
SPATIAL_HWC = (*OBSERVATION, "spatial_hwc")  # float32 (*B, N, V, V, C): SPATIAL channels-last

# Action, reward, done
ACTION = (AGENTS, "action")  # int64 (*B, N), 0 stay 1 up 2 down 3 left 4 right
REWARD = (AGENTS, "reward")  # float32 (*B, N, 1), the sum of the weighted terms
REWARD_TERMS = (AGENTS, "reward_terms")  # float32 (*B, N, 1) each, already weighted
DONE, TERMINATED, TRUNCATED = "done", "terminated", "truncated"  # bool (*B, 1)
AGENT_DONE = (AGENTS, DONE)  # bool (*B, N, 1) = episode done, broadcast
AGENT_TERMINATED = (AGENTS, TERMINATED)  # bool (*B, N, 1) = episode terminated, broadcast
AGENT_TRUNCATED = (AGENTS, TRUNCATED)  # bool (*B, N, 1) = episode truncated, broadcast

# Reward terms of the default reward (names under REWARD_TERMS)
TERM_GOAL = "goal"
TERM_TIME = "time"
TERM_COLLISION = "collision"
TERM_PBRS = "pbrs"
TERM_PATH_CONFLICT = "path_conflict"
TERM_NETWORK = "network"
REWARD_TERM_NAMES = (TERM_GOAL, TERM_TIME, TERM_COLLISION, TERM_PBRS, TERM_PATH_CONFLICT,
                     TERM_NETWORK)

# Per-agent, per-step information, (*B, N)
INFO = (AGENTS, "info")
INFO_PRIORITY = (*INFO, "priority")  # int64 rank, 0 = highest
INFO_ON_GOAL = (*INFO, "on_goal")  # bool
INFO_COLLIDED = (*INFO, "collided")  # bool, move blocked this step
INFO_PATH_CONFLICT = (*INFO, "path_conflict")  # bool
INFO_SINR_DB = (*INFO, "sinr_db")  # float32, network on only
INFO_RATE = (*INFO, "rate_bps")  # float32, network on only
INFO_BLACKOUT = (*INFO, "blackout")  # bool, network on only

# Per-episode metrics, running values (final when done), (*B, 1)
EPISODE = "episode"
EP_LENGTH = (EPISODE, "length")  # int64 steps so far
EP_SUCCESS = (EPISODE, "success")  # bool, all agents on their goals
EP_MAKESPAN = (EPISODE, "makespan")  # int64
EP_SUM_OF_COSTS = (EPISODE, "sum_of_costs")  # int64
EP_ISR = (EPISODE, "isr")  # float32, share of agents on their goal
EP_COLLISIONS = (EPISODE, "collisions")  # int64 agent-steps with a blocked move
EP_PATH_CONFLICTS = (EPISODE, "path_conflicts")  # int64 agent-steps with a path conflict
EP_MEAN_SINR = (EPISODE, "mean_sinr_db")  # float32, network on only
EP_MIN_SINR = (EPISODE, "min_sinr_db")  # float32, network on only
EP_BLACKOUT = (EPISODE, "blackout_agent_steps")  # int64, network on only

# Written by the Q-value policy (panama.models)
ACTION_VALUE = (AGENTS, "action_value")  # float32 (*B, N, 5)
CHOSEN_ACTION_VALUE = (AGENTS, "chosen_action_value")  # float32 (*B, N, 1)

# Written by the training pipeline (panama.training)
EPISODE_REWARD = (AGENTS, "episode_reward")  # float32 (*B, N, 1) running per-agent return
EPISODE_RETURN = "return"  # float32 (E,) mean agent return of an ended episode (episode stats)
DISCOUNT = (NEXT, AGENTS, "discount")  # float32 (M, 1): gamma^k of an n-step bootstrap
EXPERT = (AGENTS, "expert")  # bool (M, 1): the action is a demonstration's
MASK = "mask"  # bool (*B, T), optional in a batch: the step exists
PRIORITY = "td_error"  # float32 (M,): the replay priority TorchRL's sampler reads
PRIORITY_WEIGHT = "priority_weight"  # float32 (M,): importance weight of a prioritized sample
INDEX = "index"  # int64 (M,): storage index of a sampled item (TorchRL)
SPATIAL_BITS = "spatial_bits"  # uint8 (M, bytes): bit-packed binary channels, replay storage only
SPATIAL_Q = "spatial_q"  # uint8 (M, C_q, V, V): quantized channels, replay storage only


def leaf(key: Key) -> str:
    """The last name of a key: what a sub-TensorDict (e.g. ``td[AGENTS]``) is indexed by."""
    return key if isinstance(key, str) else key[-1]


# Observation sizes
SPATIAL_CHANNELS = 4  # 0 obstacles (1 off the map), 1 other agents, 2 intentions, 3 SINR
SINR_CHANNEL = 3  # all zeros with the network off
COST_TO_GO_CHANNEL = 4  # EnvConfig.cost_to_go: each cell's distance to the agent's own goal
VECTOR_BASE = 3  # goal offset (drow, dcol) and the on-goal flag, before the k planned offsets


@dataclass(frozen=True)
class ObservationShape:
    """Per-agent observation sizes (what a network is built for).

    The defaults are those of ``EnvConfig()`` (r = 7, k = 5); derive others with
    :func:`observation_shape` instead of writing them out.

    Attributes:
        spatial: (C, V, V) of ``SPATIAL``, V = 2r + 1.
        vector: D = 3 + 2k of ``VECTOR``.
    """

    spatial: tuple[int, int, int] = (SPATIAL_CHANNELS, 15, 15)
    vector: int = VECTOR_BASE + 2 * 5

    @property
    def view_size(self) -> int:
        """V, the side of the spatial window."""
        return self.spatial[-1]


def observation_shape(fov_radius: int, waypoints: int,
                      cost_to_go: bool = False) -> ObservationShape:
    """The observation sizes of an env with field-of-view radius r and k waypoints (and the
    cost-to-go channel when ``cost_to_go``): the one place they are derived
    (``EnvConfig.observation_shape`` calls it)."""
    v = 2 * int(fov_radius) + 1
    channels = SPATIAL_CHANNELS + int(bool(cost_to_go))
    return ObservationShape((channels, v, v), VECTOR_BASE + 2 * int(waypoints))


__all__ = [name for name in dir() if name.isupper()] + [
    "Key", "ObservationShape", "leaf", "observation_shape"]
