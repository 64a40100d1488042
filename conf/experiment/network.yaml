# @package _global_
# PANAMA with network awareness: D-Net on for every stage (SINR channel, network reward,
# lacam_net demonstrations). One deviation from the design's reward: agents resting on their
# goal do not pay the network term. Paid everywhere (experiment=network_paper), it makes agents
# leave their goals: once the goal bonus is paid, an agent whose goal lies in a weak cell gains
# by hovering beside it, episodes stop ending and greedy success falls while SINR rises
# (docs/experiments/2026-12-15-network-paper.md).
defaults:
  - override /env: network

name: panama-network
env:
  reward:
    network_on_goal: false
