# Adam without weight decay, for ablations.
name: adam
weight_decay: 0.0
