network:
  width: 64
  feature_size: 32
  pooled_frames: 8
  leaky_slope: 0.2
training:
  batch_size: 64
  learning_rate: 0.001
  validate_every: 100
