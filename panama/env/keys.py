"""TensorDict keys of the PANAMA env (one place, so models and trainers never spell them).

Shapes use ``*B`` for the env's batch size and ``N`` for the number of agents.
"""

from __future__ import annotations

AGENTS = "agents"  # the MARL group (TorchRL convention); group_map = {"agents": [...]}

# Observations, (*B, N, ...)
OBSERVATION = (AGENTS, "observation")
SPATIAL = (AGENTS, "observation", "spatial")  # float32 (*B, N, 4, V, V)
VECTOR = (AGENTS, "observation", "vector")  # float32 (*B, N, 3 + 2k)

# Action, reward, done
ACTION = (AGENTS, "action")  # int64 (*B, N), 0 stay 1 up 2 down 3 left 4 right
REWARD = (AGENTS, "reward")  # float32 (*B, N, 1), the sum of the weighted terms
REWARD_TERMS = (AGENTS, "reward_terms")  # float32 (*B, N, 1) each, already weighted
AGENT_DONE = (AGENTS, "done")  # bool (*B, N, 1) = episode done, broadcast
AGENT_TERMINATED = (AGENTS, "terminated")  # bool (*B, N, 1) = episode terminated, broadcast
AGENT_TRUNCATED = (AGENTS, "truncated")  # bool (*B, N, 1) = episode truncated, broadcast
DONE, TERMINATED, TRUNCATED = "done", "terminated", "truncated"  # bool (*B, 1)

# Reward terms (names under REWARD_TERMS)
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
INFO_PRIORITY = (AGENTS, "info", "priority")  # int64 rank, 0 = highest
INFO_ON_GOAL = (AGENTS, "info", "on_goal")  # bool
INFO_COLLIDED = (AGENTS, "info", "collided")  # bool, move blocked this step
INFO_PATH_CONFLICT = (AGENTS, "info", "path_conflict")  # bool
INFO_SINR_DB = (AGENTS, "info", "sinr_db")  # float32, network on only
INFO_RATE = (AGENTS, "info", "rate_bps")  # float32, network on only
INFO_BLACKOUT = (AGENTS, "info", "blackout")  # bool, network on only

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

__all__ = [name for name in dir() if name.isupper()]
