# @package _global_
# PANAMA with network awareness: D-Net on for every stage (the shipped panama_net).
# One deviation from the design's reward, measured in docs/training.md: agents resting on their
# goal do not pay the network term. With it paid everywhere (experiment=network_paper) stage 1
# rose to 0.85 greedy success and then fell to 0.33-0.51 while mean SINR rose from 7.6 to 9.4 dB:
# once the goal bonus is paid, an agent whose goal lies in a weak cell gains by leaving it.
defaults:
  - override /env: network

name: panama-network
env:
  reward:
    network_on_goal: false
