# @package _global_
# panama_net the fast way: start from the shipped network-off policy `panama` (all six stages
# graduated) and run the whole curriculum again with D-Net on in every stage (the SINR channel
# and the network reward, as experiment=network). Why (docs/training.md): from random weights,
# experiment=network needed 1.8M agent-steps for stage 0 alone and sat at 0.83-0.85 on stage 1,
# where the network-off run graduated stage 0 at 0.4M and stage 1 by imitation; the six stages
# from scratch would take this 2-core machine most of a day.
defaults:
  - override /env: network

name: panama-network-finetune
init_from: panama
env:
  reward:
    network_on_goal: false
demos:
  # lacam_net, the network-on expert, refines until this limit; at the default 1 s the 1,024
  # demonstration episodes of a room stage took experiment=network over 5 minutes of planning
  time_limit_s: 0.2
