# The velocity low-pass at a shorter time constant: training/ablations/velocity_lowpass/ppo_rate_lp015.yml with
# velocity_lowpass 0.08 s (0.15 there), nothing else changed (seeds 0 and 1 only). That file's header, for the rest:
# The velocity low-pass ablation: training/hyperparams/ppo.yml (the shipped PPO: trial 53, 3 M steps, w_smooth 0.3, the
# setpoint rate) with its velocity inputs (depth_rate, pitch_rate, surge_speed) low-passed with a 0.15 s time constant
# (velocity_lowpass, in the buv-gym section; training.models.VelocityLowpass), nothing else changed: the fins' thrust
# ripple drives the policy's dither at a hold (docs/diag_hold_dither). ppo.yml's header, for the rest:
# ppo for BUVDepth-v0: trial 53 of the study in runs/tune/ppo_cont, the best of its 4 best trials
# by the mean objective over 3 training seeds (75.73; the study's own run 48.85; 1000000 steps, 5 evaluations a run),
# written by: python scripts/rerank_trials.py runs/tune/ppo_cont --algo ppo --top 4 --seeds 7001 7002 --n-jobs 2 --out runs/tune/ppo_cont/rerank
# adopted with: python scripts/adopt_hyperparams.py runs/tune/ppo_cont/rerank/hyperparams.yml --algo ppo --timesteps 1500000;
# n_timesteps raised to 3000000 after the budget ablation (docs/ablation_budget_trial53: seed 4 trained on to 3 M steps
# went from test IQM 0.181 to 0.592); w_smooth raised 0.1 -> 0.3 after the smoothness ablation at 3 M steps
# (docs/ablation_smooth_trial53_3M; selection objectives 47.64 / 48.18 / 48.36 / 48.12 / 49.93 against 48.39 / 50.23 /
# 48.97 / 48.63 / 48.40 at 0.1: lower on seeds 0-3, mean 48.45 against 48.92);
# setpoint_rate: true after the setpoint-rate ablation at 3 M steps (docs/ablation_setpoint_rate; selection objectives
# 47.60 / 47.17 / 46.87 / 47.58 / 47.12 against 47.64 / 48.18 / 48.36 / 48.12 / 49.93 without: lower on all five seeds);
# the shipped seeds are these settings' runs (their command.txt: training/ablations/setpoint_rate/ppo_rate.yml,
# this file with the key set)
# the study and its re-ranking: training/data/tuned/ppo_study (rerank/ holds rerank.json and rerank.md)
# rl-baselines3-zoo's format: python -m rl_zoo3.train --algo ALGO --env BUVDepth-v0 --gym-packages buv_gym --conf-file THIS
# reads it as it is; the buv-gym section holds buv-gym's own run settings (rl-zoo3 does not read it).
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
    w_smooth: 0.3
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
  setpoint_rate: true
  velocity_lowpass: 0.08
  torch_threads: 1
