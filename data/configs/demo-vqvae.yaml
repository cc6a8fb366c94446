# A small VQ-VAE for the demo: trains on the sample dataset in about 30 s on 2 cores (1000 steps).
# Every key not given keeps its default (data-spec/codec-config.md); the paper-size model is the default config.
network:
  width: 96
  code_dim: 64
vq:
  codebook_size: 64
training:
  batch_size: 16
  learning_rate: 0.001
