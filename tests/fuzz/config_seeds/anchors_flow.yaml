network: &n {width: 8, code_dim: 8}
vq: {codebook_size: 2, init: random, reset_dead_codes: false, dead_fraction: 0}
training:
  <<: *n
  learning_rate: .inf
