# @package _global_
# PANAMA with network awareness: D-Net on for every stage.
defaults:
  - override /env: network

name: panama-network
