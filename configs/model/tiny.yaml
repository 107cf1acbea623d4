# Seconds to train: for tests and the demo.
embed_dim: 32
depth: 1
num_heads: 2
decoder_embed_dim: 32
decoder_depth: 1
decoder_num_heads: 2
mlp_ratio: 2
mask_ratio: 0.1
norm_pix_loss: false    # predict the log-Mel pixels, level included (docs/training.md: SNR90 8.8 -> 4.2 dB)
top_k_percent: 10
score_mode: complementary
score_space: normalized  # or input; calibration chooses by measured AUC
