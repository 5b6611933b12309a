# TD3 for BUVDepth-v0 (see ppo.yml for the run-level keys). Not tuned: hand-set values (its study did not
# fit in the session that tuned PPO and SAC; buv-gym tune --controller td3 runs it).
BUVDepth-v0:
  n_timesteps: 150000
  n_envs: 4
  vec_env: native
  torch_threads: 1
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  # The training distribution (the selection suite and the PID/SMC tuning use the same kwargs; the
  # four shipped files hold the same env_kwargs, tested): a random mission per episode over the
  # vehicle's envelope, currents with a vertical part, parameter randomisation and sensor noise.
  env_kwargs:
    scenario: mission
    depth_range: [0.3, 8.5]
    mission:
      kinds: {steps: 0.4, ramps: 0.25, smooth: 0.2, hold: 0.15}
      hold_range: [5.0, 30.0]
      step_range: [0.05, 4.0]
      ramp_rate_range: [0.05, 0.4]
      knot_range: [6.0, 20.0]
      submerged_start: 0.5
      start_offset: 1.0
      start_heave_speed: 0.2
      start_trim: 0.1
    current_speed: null          # drawn in [0, 0.5] m/s per episode
    current_direction: null
    current_vertical: 0.1        # deep vertical current drawn in [-0.1, 0.1] m/s
    buoyancy_margin_range: [9.0, 15.0]
    thrust_scale_range: [0.85, 1.15]
    added_mass_scale_range: [0.9, 1.1]
    depth_noise_std: 0.005
    trim_noise_std: 0.002
    init_noise: 0.02
    integral_band: 0.3           # the error integral accumulates within 0.3 m of the setpoint only
    w_hold: 1.0                  # a sharp tracking peak at zero error (5 cm scale)
    hold_error_scale: 0.05
    depth_error_scale: 10.0      # the linear tracking term pulls over the whole envelope
    w_smooth: 0.1
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  learning_rate: 1.0e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.995
  train_freq: 4
  gradient_steps: 2
  action_noise_std: 0.1
