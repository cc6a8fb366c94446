quantizer: vq
precision: bf16
network:
  width: 96
  code_dim: 64
  downsample_steps: 2
  residual_depth: 3
  dilation_growth: 3
vq:
  codebook_size: 64
  ema_decay: 0.99
  laplace_epsilon: 1e-05
  commitment: 0.02
  init: data
  reset_dead_codes: true
  dead_fraction: 0.1
training:
  batch_size: 16
  learning_rate: 0.001
  beta1: 0.9
  beta2: 0.99
  weight_decay: 0
  warmup_steps: 1000
  velocity_weight: 0.5
  validate_every: 100
