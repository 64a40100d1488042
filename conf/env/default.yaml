# Base env of every stage (docs/env.md defaults, network off); stages set map, N, max_steps.
# The training schema's env sets uniform_fraction 0.5 (half MovingAI-style episodes).
network: false
