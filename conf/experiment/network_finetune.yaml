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
    # a quarter of the design's -0.4: with -0.4 stage 0 graduated after 1.40M agent-steps, with
    # -0.1 after 0.60M (the rest equal); stage 2 plateaus below 0.9 with either (docs/training.md)
    network: -0.1
algo:
  eps_init: 0.05  # the starting policy is trained; 0.3 would replay mostly random moves
demos:
  # lacam_net, the network-on expert, refines until this limit; at the default 1 s the 1,024
  # demonstration episodes of a room stage took experiment=network over 5 minutes of planning
  time_limit_s: 0.2
  rehearsal_episodes: 256  # keep the earlier stages (the re-shipped panama's lesson)
curriculum:
  # the room stages plateau at 0.7-0.85 greedy success with the network on (greedy two-cell
  # oscillations, docs/training.md): each stage gets 2.5M agent-steps, then the run moves on
  max_stage_agent_steps: 2500000
  advance_on_budget: true
