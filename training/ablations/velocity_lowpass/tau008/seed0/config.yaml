algo: ppo
seed: 0
total_timesteps: 3000000
hyperparams:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation_fn: tanh
    log_std_init: 0.0
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.9921790816806397
  gae_lambda: 0.9872251468841929
  learning_rate: 0.00019769968100619378
  clip_range: 0.14575296011986105
  ent_coef: 0.00017263916156899455
  max_grad_norm: 0.5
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
  w_smooth: 0.3
n_envs: 32
vec_env: native
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  gamma: 0.995
eval_freq: 150000
eval_episodes: 4
checkpoint_freq: 50000
torch_threads: 1
frame_stack: 1
setpoint_rate: true
velocity_lowpass: 0.08
