# AdamW, lr 1e-4 stated for batch 64 and scaled by sqrt(batch / 64), grad-norm clip 1.0
# (panama.training.loss.OptimConfig).
name: adamw
