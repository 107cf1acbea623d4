# Default for real training on 2 cores.
embed_dim: 128
depth: 3
num_heads: 4
decoder_embed_dim: 96
decoder_depth: 2
decoder_num_heads: 4
mlp_ratio: 4
attention_time_window: -1  # a patch attends only within its own time column (80 ms) in every block: a change of
                           # background is felt in its own column only (docs/training.md; 1: +-1 column; 0: the whole clip)
mask_ratio: 0        # no mask: with train.foreground a denoising autoencoder scored in one pass (the paper's 0.1: --mask-ratio 0.1)
norm_pix_loss: false    # predict the log-Mel pixels, level included (docs/training.md: SNR90 8.8 -> 4.2 dB)
top_k_percent: 10
score_mode: complementary
score_space: normalized  # or input; calibration chooses by measured AUC
