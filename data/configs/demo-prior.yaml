# A small GPT prior for the README's demo: trains in about a minute on 2 cores on the two sample takes.
# Every key and its default: data-spec/prior-config.md. The defaults (4 layers, width 256) are for real datasets.
transformer:
  layers: 2
  heads: 4
  width: 128
training:
  warmup_steps: 50
