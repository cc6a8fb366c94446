network:
  width: 3
  steps: 10000000000
  rate: -1.5e-3
training:
  reset: yes
  init: "text"
  levels: [1, 2, 3]
audio: {strides: [5, 5], leaky_slope: 0.3}
