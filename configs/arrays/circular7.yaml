# 7-microphone array: mic 0 at the centre, 2 cm above the ring, mics 1-6 on a circle of
# R = 0.1 m at 60 degree steps. The height offset makes G^T G full rank (DESIGN.md).
# full_scale_db_spl: a digital MEMS microphone with -26 dBFS at 94 dB SPL reads 0 dBFS RMS
# at 120 dB SPL.
name: circular7
sample_rate: 48000
full_scale_db_spl: 120
speed_of_sound: 343
mics:
  - [0.0, 0.0, 0.02]
  - [0.1, 0.0, 0.0]
  - [0.05, 0.0866025404, 0.0]
  - [-0.05, 0.0866025404, 0.0]
  - [-0.1, 0.0, 0.0]
  - [-0.05, -0.0866025404, 0.0]
  - [0.05, -0.0866025404, 0.0]
