# 640 samples per frame (60-frame windows of 38400 samples)
audio:
  channels: [16, 32]
  strides: [20, 32]
  kernel: 3
text: {kernel: 3, dilations: [1, 2], output_dim: 16}
transformer: {layers: 1, heads: 2, width: 32, frames_per_condition: 3, dropout: 0}
