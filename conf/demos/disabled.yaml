# No demonstrations: pure reinforcement learning (the design's configuration).
enabled: false
