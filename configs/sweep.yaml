# The paper's grid: 2 scenarios x 17 masking ratios from 0.00 to 0.90 = 34 runs.
# The paper does not list its 17 ratios; these are denser where its best (0.10) lies.
config: default.yaml
model_preset: small
scenarios: [desert, forest]
mask_ratios: [0.0, 0.025, 0.05, 0.075, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9]
epochs: 0            # 0: train.epochs of the base config
seed: 0
out: checkpoints/sweep
