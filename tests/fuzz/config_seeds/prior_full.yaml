audio:
  channels: [16, 32, 64, 32]
  strides: [5, 5, 4, 8]
  kernel: 15
  leaky_slope: 0.3
text:
  embedding_dim: 64
  channels: 64
  kernel: 2
  dilations: [1, 2, 4, 8]
  output_dim: 32
transformer:
  layers: 2
  heads: 4
  width: 128
  mlp_ratio: 4
  dropout: 0.1
  frames_per_condition: 4
  streams: interleaved
training:
  precision: bf16
  batch_size: 32
  learning_rate: 0.0003
  beta1: 0.9
  beta2: 0.95
  weight_decay: 0.01
  warmup_steps: 50
  gradient_clip: 1
  token_corruption: 0.1
  validate_every: 100
