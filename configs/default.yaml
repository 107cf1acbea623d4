# Sky-Ear data pipeline defaults. Paths are relative to this file.
# Every key is optional; unknown keys are errors. Override on the command line with
#   --set frontend.mel.n_mels=128
frontend:
  stft:
    sample_rate: 16000   # model rate; inputs are resampled to it (libsoxr)
    n_fft: 512
    win_length: 400      # 25 ms periodic Hann, centred in the n_fft frame
    hop_length: 160      # 10 ms
    center: true
    pad_mode: reflect
  mel:
    n_mels: 64           # F
    f_min: 0
    f_max: 0             # 0: sample_rate / 2
    mel_scale: htk       # htk | slaney
    norm: none           # none | slaney
    power: 2             # 2: power spectrum, 1: magnitude
  amin: 1.0e-10
  n_frames: 96           # T: 96 x 10 ms = 0.96 s clips
patch:
  size: 8                # P; must divide F and T -> (64/8) x (96/8) = 96 patches
corpus:
  downmix: mean          # mean | first
  crossfade_seconds: 0.02  # where a drawn segment goes on into another recording
  join_groups: true      # numbered slices of one recording (split.group_regex) joined in order into
                         # one recording, levelled once; false: each file a recording of its own
  active_level:
    frame_seconds: 0.05
    active_range_db: 30  # level = RMS over frames within 30 dB of the loudest
  split:
    validation_fraction: 0.3   # held-out groups: validation loss, then split between calibration and
                               # evaluation, which need tens of groups per role (docs/calibration.md)
    seed: 0
    group_regex: "^(.*)[-_][0-9]+_?$"   # numbered slices of one recording stay together
mixer:
  seed: 0
  level_jitter_db: 3
  switch_probability: 0  # share of training clips whose UAV background switches segment inside the clip
test_audio:
  duration_seconds: 12
  victim_clip_seconds: 1
  victim_clips: 2
  victim_window_range_db: 10
  level_jitter_db: 0
array: arrays/circular7.yaml
scenarios_dir: scenarios
# Sections of later stages (read by `skyear train`):
train:
  model_preset: small    # configs/model/<preset>.yaml; --model wins
  epochs: 40            # the denoising small model is still learning at 20: calibration balanced accuracy
                        # 0.745 / 0.778 at 20, 0.818 / 0.825 at 40 (seeds 0 / 1; docs/results: "Longer training, and the model's size")
  batch_size: 64
  samples_per_epoch: 2048
  validation_samples: 256
  base_lr: 1.0e-3        # lr = base_lr * batch_size / 256 (MAE's rule). MAE's 1.5e-4 is for batches of 4096; at 64 it
                         # gives 3.75e-5 and `small` is still far from done at 40 epochs: 1e-3 halves the validation loss
                         # (0.225 -> 0.115) and lifts calibration balanced accuracy 0.935 / 0.932 -> 0.985 / 0.988
                         # (desert seeds 0 / 1; docs/results: "A learning rate for batches of 64")
  warmup_epochs: 2
  weight_decay: 0.05
  clip_grad_norm: 1.0
  early_stop_patience: 0
  workers: 2
  seed: 0
  precision: auto        # auto | fp32 | bf16: bf16 autocast of the steps where the CPU has bf16 matrix products
  foreground:            # denoising target (docs/training.md): synthetic sounds added to the input only
    probability: 1       # share of clips given one; 0: background alone (the paper). 1 with the small
                         # preset's rho 0: the calibration split's best balanced accuracy under the default
                         # tail rule at a ninth of the cost (docs/results: "A denoising Sentinel")
    snr_min_db: -10      # its RMS over its span against the clip's RMS
    snr_max_db: 10
# Read by `skyear calibrate` and `skyear evaluate` (docs/calibration.md):
calibrate:
  policy: target-far         # target-far | max-balanced-accuracy | gamma-quantile
  target_far_per_hour: 1     # target-far: false alarms per hour of victim-free audio
  gamma_quantile: 0.9        # gamma-quantile: DCASE baselines' q
  tail: exponential          # target-far: also no lower than where a tail fit to the false-alarm peaks puts the target
                             # rate (exponential | gpd), or where audio from new background recordings raises it
                             # (recording-shift: the recordings' own spread), or empirical (the calibration audio's own
                             # false alarms only): 20 min of audio cannot show 1 per hour (docs/calibration.md)
  tail_fraction: 0.05        # tail fit: the share of victim-free windows above its base level
  victims_per_height: 50     # calibration audios with a victim at each scenario height (or each SNR)
  snr_db: [-10, -5, 0, 5]    # victims scaled to these span SNRs (dB); []: at the scenario heights
  victim_free: 100           # calibration audios without
  hop_seconds: 0.5           # sliding 0.96 s clips every 0.5 s
  victim_fraction: 0.5       # share of victim recording groups reserved for calibration
  background_fraction: 0.5   # share of held-out UAV / ambience recording groups, likewise
  window_overlap: 0.5        # window-level positives: >= half the clip inside the victim span
  pauc_max_fpr: 0.1
  choose_by: operating-point   # candidates compared by balanced accuracy at their own D_th (ties: window AUC) | auc
  cost_tolerance: 0.01       # of those within this much of the best, the one with the cheapest score passes (0: the best)
  score_modes: [complementary, fixed]   # candidate scorings: every mode x space;
  score_spaces: [normalized, input]     # x norm, each a candidate for choose_by
  score_norms: [raw, zscore, mahalanobis, mel-zscore, mel-mahalanobis]   # normalised norms: complementary masks (or rho 0) only
  score_mask_ratios: []      # candidate rho of the score masks (each x mode x space x norm); []: the training rho
  score_mask_shapes: [random]   # candidate shapes of the score masks: random, time (whole columns), frequency (rows)
  statistics_audios: 50      # victim-free audios of the model's training recordings for the norms' statistics
  adaptive_modes: [none]     # candidate background-adaptive scores (none, median, cfar), each x scoring (and the
                             # baselines'); median/cfar: every audio follows a lead-in of its background (the warm-up)
  cfar:
    history_windows: 16      # windows (8 s) before the guard whose median and MAD the score is measured against
    guard_windows: 2         # most recent windows left out: they overlap the current clip
  confirm: [1/1, 2/3]        # k-of-n candidates ("k/n"), each x adaptive mode: the k-th largest of the last n window scores.
                             # 2/3 ignores a single window lifted by a change of background recording; the MAE's calibration
                             # chose it (balanced accuracy 0.81 -> 0.865, seeds 0 / 1; docs/results: "What sets the MAE's threshold")
  seed: 0
  batch_size: 8              # windows per MAE call: 8 keeps the passes' activations under glibc's mmap threshold
  precision: auto            # score passes: auto (bf16 where the CPU has bf16 matrix products, else fp32) | fp32 | bf16;
                             # recorded in calib.json and the exported model, whose runtime scores the same way
evaluate:
  count: 100                 # audios with a victim per height, and victim-free audios
  victim_free: 0             # victim-free audios, if not count (0: as count); rates near 1/h need hours of them
  seed: 0
  baselines: [band-energy, dense-ae]
  band_energy:
    f_low_hz: 300
    f_high_hz: 4000
    floor_rise_seconds: 3
    floor_fall_seconds: 0.1
    floor_init_seconds: 0.5
  dense_ae:                  # DCASE 2020 Task 2 baseline autoencoder
    context_frames: 5
    hidden: 128
    hidden_layers: 4
    bottleneck: 8
    epochs: 10
    training_mixes: 512
    batch_size: 512
    learning_rate: 1.0e-3
    seed: 0
    foreground:              # the MAE's denoising target (train.foreground), for a fair comparison: on by
      probability: 1         # default as the MAE's is (it raised the dense AE's calibration balanced accuracy too)
# Read by `skyear run` (docs/localization.md): the onboard chain on a multi-channel recording.
search:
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
