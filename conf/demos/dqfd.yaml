# DQfD (panama.training.dqfd.demos.DemoConfig): planner demonstrations replayed in the env, kept in
# the prioritized buffer with a priority bonus, a large-margin loss on the expert's action, and a
# pretraining phase on them before epsilon-greedy collection starts in each stage.
enabled: true
