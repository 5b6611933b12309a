# The setpoint-rate ablation for ppo_lstm: training/hyperparams/ppo_lstm.yml (the shipped setting) with the setpoint's rate
# appended to each observation (setpoint_rate: true, in the buv-gym section), nothing else changed; the same input as
# the shipped PPO's (ppo_rate.yml). That file's header, for the rest:
# RecurrentPPO (sb3-contrib, an LSTM policy) for BUVDepth-v0 (see ppo.yml for the run-level keys).
# Not tuned on its own (a trial costs about 7x a PPO trial's wall time): PPO's tuned values (trial 18
# of training/data/tuned/ppo_study) for the optimiser, a 64x64 network after a 64-unit LSTM, 128-step rollouts.
# rl-baselines3-zoo's format: python -m rl_zoo3.train --algo ALGO --env BUVDepth-v0 --gym-packages buv_gym --conf-file THIS
# reads it as it is; the buv-gym section holds buv-gym's own run settings (rl-zoo3 does not read it).
BUVDepth-v0:
  n_timesteps: 600000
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
  policy: MlpLstmPolicy
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=0.0,
    lstm_hidden_size=64)
  n_steps: 128
  batch_size: 512
  n_epochs: 10
  gamma: 0.9947001010067239
  gae_lambda: 0.9472519410166982
  learning_rate: 0.00019456673438891336
  clip_range: 0.15020733443278642
  ent_coef: 4.953871837643281e-06
  max_grad_norm: 0.5
buv-gym:
  vec_env: native
  setpoint_rate: true
  torch_threads: 1
