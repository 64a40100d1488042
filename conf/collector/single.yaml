# In-process Collector, for debugging.
kind: single
num_workers: 1
