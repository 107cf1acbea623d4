# skyear-onboard's search options (its --config): the Sentinel, the Responder and the localiser.
# The same keys as the search: section of configs/default.yaml (a test keeps the two equal);
# every key is optional. Override with --set responder.weighting=phat.
sentinel:
  hop_seconds: 0             # 0: the hop the model was calibrated at (its metadata), so D_th's rate holds
  refractory_seconds: 2
  confirm_k: 1
  confirm_n: 1
  threshold: 0               # 0: the model's calibrated D_th
responder:
  retro_seconds: 0.5           # tau_retro: window starts this long before t_trig (end of the triggering clip)
  post_seconds: 0            # tau_post: and ends this long after it
  gcc:
    max_lag_margin_samples: 2
    f_lo: 300                # Hz; below, rotor tones and little voice (runtime/responder.h)
    f_hi: 4000               # Hz; above, little voice and more air absorption
    beta: 1                  # PHAT exponent
    upsample: 4
    parabolic: true
  weighting: noise-aware     # phat | noise-aware (subtracts the ego-noise cross-spectrum)
  noise_source: background   # background (Sentinel-cleared windows) | before-window
  noise_memory_seconds: 10   # background: time constant of the forgetting average
  noise_seconds: 1           # before-window: the stretch's length
  noise_gap_seconds: 0       # before-window: and its distance before the window
  snr_weight: none           # none | wiener | ml
  noise_smoothing_hz: 40
  weight_mics_by_peak: true
  ground_side: false         # true: a flat array's sky-side DoA is mirrored to the ground side (else refused)
  min_quality: 0.1
localizer:
  huber_delta: 2             # m
  irls_iterations: 20
  angular_weights: true      # weigh rays by (nearest range / range)^2: angular misses
  convergence_tol: 1.0e-6
  max_condition: 1.0e5
  max_relative_uncertainty: 1  # refuse a fix whose 95% semi-axis exceeds its range
  doa_sigma_deg: 2           # a ray's a-priori error, for that test
  use_ground_prior: false
  ground_z: 0
  ground_sigma: 1
consensus:                   # positions only from consistent rays (runtime/ray_consensus.h)
  enabled: true              # false: every usable ray into one least squares (the old way)
  max_elevation_deg: 0       # a usable ray above the horizon is sky-side: refused
  consistency_deg: 10        # a ray agrees with a position when it points within this angle
  min_rays: 4                # agreeing rays a position needs
  min_spread_deg: 10         # angle their origins must span at the position (baseline / range)
  max_range_m: 100           # no position farther than this from its nearest agreeing ray
  min_pair_angle_deg: 1      # a pair of rays proposes a point only at this angle or more
  pair_with_last: 64         # a new ray proposes with this many latest rays (0: all)
  max_hypotheses: 50000      # beyond, the least supported half is dropped
  refine_top: 8              # proposals refined, best first, until one passes
ring_seconds: 8              # tau_b (what it holds beyond the Responder's needs is its retroactive reach)
observe: anomalous-windows   # anomalous-windows (every window above D_th) | triggers
awake_seconds: 10            # after (and, as far as the ring holds, before) a trigger, observe every window
always_on_responder: false
