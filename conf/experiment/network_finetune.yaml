# @package _global_
# How panama_net is made: start from the shipped network-off policy `panama` (all six stages
# graduated) and run the whole curriculum again with D-Net on in every stage (the SINR channel
# and the network reward, as experiment=network). From random weights, experiment=network needs
# several times the network-off agent-steps per stage, and the six stages would take a 2-core
# CPU most of a day (docs/experiments/2026-12-15-network-scratch.md).
defaults:
  - override /env: network

name: panama-network-finetune
init_from: panama_v1  # the six-stage policy (shipped as `panama` until the imitation recipe)
env:
  reward:
    network_on_goal: false
    # a quarter of the design's -0.4: stage 0 graduates in under half the agent-steps;
    # the room stages stay below 0.9 with either (docs/experiments/2026-12-15-network-finetune.md)
    network: -0.1
algo:
  eps_init: 0.05  # the starting policy is trained; 0.3 would replay mostly random moves
demos:
  # lacam_net, the network-on expert, refines until this limit; at the default 1 s the 1,024
  # demonstration episodes of a room stage take over 5 minutes of planning on 2 cores
  time_limit_s: 0.2
  rehearsal_episodes: 256  # keep the earlier stages: each graduation empties the buffer
curriculum:
  # the room stages plateau at 0.7-0.85 greedy success with the network on (greedy two-cell
  # oscillations): each stage gets 2.5M agent-steps, then the run moves on
  max_stage_agent_steps: 2500000
  advance_on_budget: true
