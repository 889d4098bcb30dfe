algorithm: sac_autotune
observation: pixels
pixels: {size: 12, strides: [2, 2, 2], encoder_tau: 0}
# expect: 3:29: pixels: the encoder's convolution 3 (32 filters, kernel 3, stride 2) does not fit its 2 × 2 × 32 input
# expect: 3:53: pixels.encoder_tau must be in (0, 1] (got 0)
