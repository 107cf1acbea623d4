# The reference benchmark configuration of DESIGN.md.
embed_dim: 192
depth: 4
num_heads: 3
decoder_embed_dim: 128
decoder_depth: 2
decoder_num_heads: 4
mlp_ratio: 4
mask_ratio: 0.1
norm_pix_loss: false    # predict the log-Mel pixels, level included (docs/training.md: SNR90 8.8 -> 4.2 dB)
top_k_percent: 10
score_mode: complementary
score_space: normalized  # or input; calibration chooses by measured AUC
