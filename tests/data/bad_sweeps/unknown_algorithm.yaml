name: x
grid:
  algorithm: [ddpg, sacc]
# expect: 3:21: `algorithm`: unknown variant `sacc`, expected one of `ddpg`, `td3`, `sac`, `sac_autotune`, `d4pg`
