frontend:
  mel:
    n_mels: 32
corpus:
  group_regex: "(.*)_[0-9]+$"

#--set
mixer.snr_db=[0, 5]
frontend.n_frames=64
