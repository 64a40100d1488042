# Prioritized replay in a memory-mapped file (scratch_dir, default <run dir>/replay).
storage: memmap
compact: true
