# Prioritized replay in RAM with compact observations (panama.training.buffer.BufferConfig).
storage: memory
compact: true
