# The paper's flyover (Sec. V, Fig. "flyover"), desert: victim at (0, 0, 0) calling
# repeatedly; the UAV starts at (-500, -4, h), flies along y to 5 m, then along x from -500
# to 200 m at y = 5 m, h = 5 m. The paper observes at hover points but does not state their
# spacing: every 10 m, 2 s each (72 points), and the 5 m/s transit between them recorded too,
# as the onboard ring buffer would (284 s): a Responder window then never joins audio from
# two places. scripts/flyover_sweep.sh measures other spacings. Paths are relative to this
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
  kind: hover-points                  # hover-points | continuous
  waypoints_m:
    - [-500, -4, 5]
    - [-500, 5, 5]
    - [200, 5, 5]
  spacing_m: 10                       # a hover point every 10 m along each leg
  hover_seconds: 2
  transit_speed_mps: 5                # 0: hovers only, back to back; > 0: also record the transit
  speed_mps: 5                        # continuous flight only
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
