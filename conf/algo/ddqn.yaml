# Double DQN (design §4 defaults, panama.training.loss.AlgoConfig).
double_dqn: true
