# The held-out test suite of `buv-gym benchmark --suite test`: a distribution the shipped policy was
# not trained on (it saw setpoint steps surface/1..5 m every 30 s from the surface, currents up to
# 0.5 m/s, buoyancy margin 9..15 N, thrust x0.85..1.15, added mass x0.9..1.1, depth noise 0.005 m,
# trim noise 0.002 rad; training/pretrained/config.yaml).
#
# Format (a user's own suite takes the same keys; `buv-gym benchmark --suite PATH.yml`):
#   suite, description: a name and a sentence
#   seeds: episodes per case; base_seed: case k is seeded base_seed + 100 k (episode i: + i)
#   defaults: env kwargs for every group (any BUVDepth-v0 argument)
#   groups: a list of cases, each with
#     name (unique), duration (s, default 60),
#     exactly one of setpoints: [[time s, depth m], ...] (optional interpolation: step | linear)
#                 or generator: {name: ramp | staircase | sinusoid | random_smooth, ...its arguments},
#     initial_state: {depth, trim, nu, fin_frequency} (optional; default floating at rest),
#     current: m/s, or a list of speeds (one case per speed; seeded directions),
#     env_kwargs: more env kwargs for this group (parameter shifts, sensor noise, vertical current).
# Every value is checked when the suite is loaded; an error names the group and the key.
suite: test
description: >-
  Held-out cases: staircases, ramps, a sinusoid and a smooth random trajectory, small steps, a deep
  step and a long rise, submerged starts, vertical currents, parameter shifts beyond the training
  ranges and sensor noise above the training's.
seeds: 5
base_seed: 500000
defaults: {}
groups:
  - name: staircase_down
    generator: {name: staircase, depths: [5.0, 4.0, 3.0, 2.0, 1.0], hold: 14.0}
    initial_state: {depth: 5.0, fin_frequency: 1.95}
    duration: 70
    current: 0.25
  - name: staircase_up
    generator: {name: staircase, depths: [1.0, 2.0, 3.0, 4.0, 5.0], hold: 14.0}
    duration: 70
    current: 0.25
  - name: ramp_down
    generator: {name: ramp, start: 1.0, end: 6.0, start_time: 15.0, duration: 40.0}
    duration: 75
    current: [0.0, 0.5]
  - name: ramp_up
    generator: {name: ramp, start: 6.0, end: 1.0, start_time: 10.0, duration: 40.0}
    initial_state: {depth: 6.0, fin_frequency: 1.95}
    duration: 70
    current: 0.25
  - name: sinusoid
    generator: {name: sinusoid, mean: 3.0, amplitude: 1.0, period: 30.0, duration: 90.0}
    initial_state: {depth: 3.0, fin_frequency: 1.95}
    duration: 90
    current: 0.25
  - name: random_smooth
    generator: {name: random_smooth, low: 1.0, high: 6.0, duration: 90.0, knot_interval: 12.0, seed: 11}
    duration: 90
    current: 0.25
  - name: small_steps
    setpoints: [[0.0, 2.0], [15.0, 2.1], [30.0, 2.0], [45.0, 1.9], [60.0, 2.0]]
    initial_state: {depth: 2.0, fin_frequency: 1.95}
    duration: 75
    current: 0.25
  - name: deep_step
    setpoints: [[0.0, 8.0]]
    duration: 80
    current: 0.25
  - name: long_rise
    setpoints: [[0.0, 1.0]]
    initial_state: {depth: 8.0, fin_frequency: 1.95}
    duration: 80
    current: 0.25
  - name: submerged_start
    setpoints: [[0.0, 3.0]]
    initial_state: {depth: 4.0, trim: 0.08, nu: [0.0, 0.0, 0.2, 0.0, 0.0, 0.0]}
    duration: 60
    current: 0.25
  - name: downwelling
    setpoints: [[0.0, 3.0], [30.0, 1.5]]
    env_kwargs: {current_vertical_fixed: 0.2}
    current: 0.25
  - name: upwelling
    setpoints: [[0.0, 3.0], [30.0, 1.5]]
    env_kwargs: {current_vertical_fixed: -0.2}
    current: 0.25
  - name: light_vehicle
    setpoints: [[0.0, 3.0], [30.0, 1.0]]
    env_kwargs: {buoyancy_margin_range: [6.0, 6.0]}
    current: 0.25
  - name: buoyant_vehicle
    setpoints: [[0.0, 3.0], [30.0, 1.0]]
    env_kwargs: {buoyancy_margin_range: [18.0, 18.0]}
    current: 0.25
  - name: weak_fins_heavy_water
    setpoints: [[0.0, 3.0], [30.0, 1.0]]
    env_kwargs: {thrust_scale_range: [0.75, 0.75], added_mass_scale_range: [1.2, 1.2]}
    current: 0.25
  - name: strong_fins_light_water
    setpoints: [[0.0, 3.0], [30.0, 1.0]]
    env_kwargs: {thrust_scale_range: [1.25, 1.25], added_mass_scale_range: [0.8, 0.8]}
    current: 0.25
  - name: depth_noise_2cm
    setpoints: [[0.0, 3.0], [30.0, 2.0]]
    env_kwargs: {depth_noise_std: 0.02, trim_noise_std: 0.005}
    current: 0.25
  - name: depth_noise_5cm
    setpoints: [[0.0, 3.0], [30.0, 2.0]]
    env_kwargs: {depth_noise_std: 0.05, trim_noise_std: 0.01}
    current: 0.25
