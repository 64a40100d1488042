# Prioritized replay without the compact encoding (float32 observations, ~3.7 KB/transition).
storage: memory
compact: false
vector_dtype: float32
