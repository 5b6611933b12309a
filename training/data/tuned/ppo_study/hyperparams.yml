# ppo for BUVDepth-v0: the best trial (51, objective 48.59) of the study 'ppo'
# (43 complete, 59 pruned trials; 1000000 steps per trial, 5 evaluations, median pruner from step 500000 on; selection suite, 4 seed(s) per case),
# written by: buv-gym tune --controller ppo --trials 101 --timesteps 1000000 --evaluations 5 --n-jobs 2 --hyperparams training/data/tuned/ppo_study/base.yml --out runs/tune/ppo, resumed from 81 trials (copied from training/data/tuned/ppo_study) on 2026-12-22 to 106 (102 counted: 43 complete, 59 pruned; 4 failed on 2026-12-20), 4826 s of new trials on 2 workers beside other runs; the best stays trial 51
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
  gamma: 0.9930474882133331
  gae_lambda: 0.9742222698521024
  learning_rate: 0.0001956923792711725
  clip_range: 0.1292456815941412
  ent_coef: 2.3080112923149807e-06
  max_grad_norm: 0.5
buv-gym:
  vec_env: native
  torch_threads: 1
