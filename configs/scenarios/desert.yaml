# Desert search: wind ambience, free-space-like propagation (paper, Sec. V).
name: desert
levels:
  uav_db_spl: 75
  ambience_db_spl: 25
  victim_db_spl: 120     # at 1 m, a distressed scream
propagation:
  law: intensity         # waveform x d^-alpha/2: alpha = 2 is free space (DESIGN.md); amplitude: the paper read literally, a stress setting
  alpha: 2.0
  reference_distance_m: 1.0
heights_m: [5, 10, 15, 20]
paper_threshold: 1.57    # the paper's D_th, for reference; calibration decides ours
