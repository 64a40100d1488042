# CSV + TensorBoard event files.
backends: [csv, tensorboard]
