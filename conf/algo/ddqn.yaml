# Double DQN with 3-step returns, batch 256 under bf16 autocast where the CPU has it
# (panama.training.loss.AlgoConfig; experiment=paper sets the design's TD(0), batch 64, fp32).
double_dqn: true
