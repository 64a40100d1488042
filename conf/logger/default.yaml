# CSV (always) + wandb, offline unless $WANDB_MODE says otherwise.
backends: [csv, wandb]
