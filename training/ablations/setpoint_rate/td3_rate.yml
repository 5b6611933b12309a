# The setpoint-rate ablation for td3: training/hyperparams/td3.yml (the shipped setting) with the setpoint's rate
# appended to each observation (setpoint_rate: true, in the buv-gym section), nothing else changed; the same input as
# the shipped PPO's (ppo_rate.yml). That file's header, for the rest:
# td3 for BUVDepth-v0: the best trial (60, objective 132.8) of the study 'td3'
# (20 complete, 52 pruned trials; 150000 steps per trial, 5 evaluations, median pruner from step 75000 on; selection suite, 4 seed(s) per case),
# written by: buv-gym tune --controller td3 --trials 100 --timesteps 150000 --evaluations 5 --n-jobs 1 --seed 11 (and a second worker with --seed 23) --out runs/tune/td3_s4, resumed from 24 trials and stopped at 72 (files written by the same command with --trials 72)
# adopted with: python scripts/adopt_hyperparams.py training/data/tuned/td3_study/hyperparams.yml --algo td3 --timesteps 300000
BUVDepth-v0:
  n_timesteps: 300000
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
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
  policy_kwargs: dict(net_arch=[128, 128])
  learning_rate: 0.0004970197134868397
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.9901093938615844
  train_freq: 4
  gradient_steps: 2
  tau: 0.035460951440122776
  noise_type: normal
  noise_std: 0.1
buv-gym:
  vec_env: native
  setpoint_rate: true
  torch_threads: 1
