algo: td3
seed: 1
total_timesteps: 300000
hyperparams:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 128
    - 128
  learning_rate: 0.0004970197134868397
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.9901093938615844
  train_freq: 4
  gradient_steps: 2
  tau: 0.035460951440122776
  action_noise_std: 0.1
env_kwargs:
  scenario: mission
  depth_range:
  - 0.3
  - 8.5
  mission:
    kinds:
      steps: 0.4
      ramps: 0.25
      smooth: 0.2
      hold: 0.15
    hold_range:
    - 5.0
    - 30.0
    step_range:
    - 0.05
    - 4.0
    ramp_rate_range:
    - 0.05
    - 0.4
    knot_range:
    - 6.0
    - 20.0
    submerged_start: 0.5
    start_offset: 1.0
    start_heave_speed: 0.2
    start_trim: 0.1
  current_speed: null
  current_direction: null
  current_vertical: 0.1
  buoyancy_margin_range:
  - 9.0
  - 15.0
  thrust_scale_range:
  - 0.85
  - 1.15
  added_mass_scale_range:
  - 0.9
  - 1.1
  depth_noise_std: 0.005
  trim_noise_std: 0.002
  init_noise: 0.02
  integral_band: 0.3
  w_hold: 1.0
  hold_error_scale: 0.05
  depth_error_scale: 10.0
  w_smooth: 0.1
n_envs: 4
vec_env: native
normalize:
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
eval_freq: 15000
eval_episodes: 4
checkpoint_freq: 50000
torch_threads: 1
frame_stack: 1
setpoint_rate: true
