# The base file of the PPO study in this folder: the settings its trials ran with and no trial samples
# (the env_kwargs, the vector env, the normalisation, the fixed SB3 keywords). It is training/hyperparams/ppo.yml
# of the study's time: the same file as today's but for the smoothness weight (w_smooth 0.1; the shipped PPO
# trains at 0.3 since the smoothness ablation). The sampled keys below (learning_rate, n_steps, ...) are the
# adopted trial's and are replaced by each trial's own. Resume the study with
#   buv-gym tune --controller ppo --hyperparams training/data/tuned/ppo_study/base.yml ...
# (buv-gym tune records a study's recipe and refuses to resume it under another).
BUVDepth-v0:
  n_timesteps: 3000000
  n_envs: 32
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    gamma: 0.995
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
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=0.0)
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.9921790816806397
  gae_lambda: 0.9872251468841929
  learning_rate: 0.00019769968100619378
  clip_range: 0.14575296011986105
  ent_coef: 0.00017263916156899455
  max_grad_norm: 0.5
buv-gym:
  vec_env: native
  torch_threads: 1
