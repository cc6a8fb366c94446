quantizer: rvq
vq: {codebook_size: 512, ema_decay: 0.99}
residual: {layers: 6, dropout_probability: 0.2}
training: {batch_size: 32}
