# @package _global_
# PANAMA with network awareness and the design's reward as written: every agent pays the network
# term every step, on its goal too (see experiment=network for why the shipped run differs).
defaults:
  - override /env: network

name: panama-network-paper
