# SAC for BUVDepth-v0 (see ppo.yml for the run-level keys).
BUVDepth-v0:
  n_timesteps: 300000
  n_envs: 4
  vec_env: native
  torch_threads: 1
  env_kwargs:
    scenario: random_steps
    current_speed: null
    current_direction: null
    buoyancy_margin_range: [9.0, 15.0]
    thrust_scale_range: [0.85, 1.15]
    added_mass_scale_range: [0.9, 1.1]
    depth_noise_std: 0.005
    trim_noise_std: 0.002
    init_noise: 0.02
    w_smooth: 0.3
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  learning_rate: 3.0e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.995
  tau: 0.005
  train_freq: 4
  gradient_steps: 2
