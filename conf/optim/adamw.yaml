# AdamW, lr 1e-4, grad-norm clip 1.0 (panama.training.loss.OptimConfig).
name: adamw
