# Plain DQN target (max over the target network), for ablations.
double_dqn: false
