# Forest search: birds and insects, extra loss from vegetation scattering (paper, Sec. V).
name: forest
levels:
  uav_db_spl: 75
  ambience_db_spl: 35
  victim_db_spl: 120
propagation:
  law: intensity         # waveform x d^-alpha/2 (DESIGN.md); amplitude: the paper-literal stress setting
  alpha: 2.5
  reference_distance_m: 1.0
heights_m: [15, 20, 35, 50]
paper_threshold: 1.33
