# Base env of every stage (design §2 defaults, network off); stages set map, N, max_steps.
network: false
