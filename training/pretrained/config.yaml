algo: ppo
seed: 2
total_timesteps: 8000000
hyperparams:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: 0.0
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
env_kwargs:
  scenario: random_steps
  current_speed: null
  current_direction: null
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
  w_smooth: 0.1
  depth_error_scale: 2.5
n_envs: 32
vec_env: native
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  gamma: 0.995
eval_freq: 20000
eval_episodes: 8
checkpoint_freq: 50000
torch_threads: 1
