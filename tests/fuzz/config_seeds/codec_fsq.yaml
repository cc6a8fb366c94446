quantizer: fsq
network: {width: 32, code_dim: 4, downsample_steps: 1}
fsq:
  levels: [8, 5, 5, 5]
training: {batch_size: 8, learning_rate: 2e-4, warmup_steps: 0, validate_every: 10}
