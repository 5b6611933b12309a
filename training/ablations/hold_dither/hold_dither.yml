# A diagnostic suite (not one of the benchmark's: it has no stored oracle references, so its report gives metrics, not scores):
# buv-gym benchmark --suite training/ablations/hold_dither/hold_dither.yml --no-pretrained --model "NAME=MODELS" ...
#   --out docs/diag_hold_dither (the whole command is in its report)
suite: hold_dither
description: >-
  What drives the fins' dither at a calm hold: a 60 s hold at 3 m from rest at 3 m, with the test
  suite's current, without current, without the fins' thrust ripple, and with the training's sensor noise.
seeds: 5
base_seed: 910000
defaults: {}
groups:
  - name: hold_current
    setpoints: [[0.0, 3.0]]
    initial_state: {depth: 3.0, fin_frequency: 1.95}
    current: 0.25
  - name: hold_still_water
    setpoints: [[0.0, 3.0]]
    initial_state: {depth: 3.0, fin_frequency: 1.95}
    current: 0.0
  - name: hold_still_no_ripple
    setpoints: [[0.0, 3.0]]
    initial_state: {depth: 3.0, fin_frequency: 1.95}
    current: 0.0
    env_kwargs: {fin_ripple: false}
  - name: hold_current_training_noise
    setpoints: [[0.0, 3.0]]
    initial_state: {depth: 3.0, fin_frequency: 1.95}
    current: 0.25
    env_kwargs: {depth_noise_std: 0.005, trim_noise_std: 0.002}
