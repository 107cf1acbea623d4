# A search flight that cruises instead of hovering, desert: victim at (0, 0, 0) calling
# repeatedly; the UAV flies at 5 m/s along y = 5 m, h = 5 m, from x = -100 to 60 m without
# stopping (32 s), so the array moves 5 m during each 1 s Responder window and, passing the
# victim, the direction to it turns by tens of degrees within one window. Same levels,
# array, rotors and ambience as desert.yaml (the hover route). Paths are relative to this
# file. Keys: docs/flight.md.
base_config: ../default.yaml          # corpus preparation and the test-audio protocol
scenario: ../scenarios/desert.yaml    # levels (dB SPL) and propagation law
array: ../arrays/circular7.yaml
seed: 0
victim:
  position_m: [0, 0, 0]
  first_call_s: 0                     # emission time of the first call
  pause_s: [0.5, 1.5]                 # pause between calls, uniform
  clips_per_call: 2                   # a call: 2 active 1 s clips of different recordings,
  clip_seconds: 1                     # as in the 2 s victim segment of the test audio
trajectory:
  kind: continuous                    # hover-points | continuous
  waypoints_m:
    - [-100, 5, 5]
    - [60, 5, 5]
  spacing_m: 10                       # hover points only
  hover_seconds: 2                    # hover points only
  transit_speed_mps: 5                # hover points only
  speed_mps: 5                        # continuous flight
  yaw: fixed                          # fixed | along-track
  yaw_rad: 0
  roll_rad: 0
  pitch_rad: 0
rotors:
  positions_m:                        # body frame: x forward, y left, z up
    - [0.2, 0.2, 0.05]
    - [0.2, -0.2, 0.05]
    - [-0.2, 0.2, 0.05]
    - [-0.2, -0.2, 0.05]
ambience:
  plane_waves: 16                     # diffuse field: independent far plane waves
render:
  pose_rate_hz: 50
  observation_seconds: 1              # continuous flight: truth per window
  interpolation:
    half_width: 16                    # 32-tap Kaiser-windowed sinc
    kaiser_beta: 10
    phases: 2048
