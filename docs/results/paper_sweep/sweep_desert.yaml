# The desert half of configs/sweep.yaml (the same run folders), as run for docs/results/paper_sweep.
config: ../../../configs/default.yaml
model_preset: small
scenarios: [desert]
mask_ratios: [0.0, 0.025, 0.05, 0.075, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9]
epochs: 0
seed: 0
out: checkpoints/sweep
evaluate:
  heights: []
  snr_db: [-15, -10, -5, 0, 5, 10, 15]
  count: 0
  snr_count: 40
  baselines: true
