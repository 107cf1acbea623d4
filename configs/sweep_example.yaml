# The example sweep behind docs/results/ (issue 4): both scenarios x 5 masking ratios of the
# `small` preset, 12 epochs each (instead of the base config's 40) so the grid fits in about
# half an hour on a 2-core machine. Use configs/sweep.yaml for the paper's full 34-run grid.
config: default.yaml
model_preset: small
scenarios: [desert, forest]
mask_ratios: [0.0, 0.1, 0.25, 0.5, 0.75]
epochs: 12
seed: 0
out: checkpoints/sweep_example
