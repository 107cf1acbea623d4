# The paper's grid: 2 scenarios x 17 masking ratios from 0.00 to 0.90 = 34 runs.
# The paper does not list its 17 ratios; these are denser where its best (0.10) lies.
config: default.yaml
model_preset: small
scenarios: [desert, forest]
mask_ratios: [0.0, 0.025, 0.05, 0.075, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9]
epochs: 0            # 0: train.epochs of the base config
seed: 0
out: checkpoints/sweep
evaluate:            # after training: every run calibrated (calibrate section of the base config), then
                     # each scenario's models evaluated together on the same test audio
  heights: []        # []: each scenario's heights (the paper's figure: detection vs rho, a line per height)
  snr_db: [-15, -10, -5, 0, 5, 10, 15]   # victim-span SNRs for SNR50 / SNR90 vs rho; []: none
  count: 0           # victim audios per height, and victim-free audios; 0: evaluate.count of the base config (100)
  snr_count: 40      # per SNR (and victim-free) in the SNR evaluation; 0: as count
  baselines: true    # band-energy and dense AE on the same audio, calibrated on the first model's calibration set
