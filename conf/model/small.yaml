# A smaller dual-stream network (tests, quick CPU experiments).
name: dual_stream
conv_channels: [8, 16]
conv_strides: [2, 2]
vector_hidden: [32]
head_hidden: [64]
