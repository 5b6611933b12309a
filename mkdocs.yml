# The documentation site: mkdocs build --strict (tests/test_docs_site.py builds it with warnings as errors)
site_name: buv-gym
site_description: A Gymnasium benchmark for depth control of a biomimetic underwater vehicle without swim bladder
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 2
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
nav:
  - Home: guide/index.md
  - The environment: guide/env.md
  - Physics and design: design.md
  - The benchmark: guide/benchmark.md
  - Tutorials: guide/tutorials.md
  - API: guide/api.md
  - Results:
      - Test suite (held out): benchmark_test/report.md
      - Train suite: benchmark/report.md
      - Targets: targets.md
      - "The oracle as upper reference": oracle.md
      - "Ablation: budget": ablation_budget/report.md
      - "Ablation: budget (3 M steps, the shipped setting)": ablation_budget_trial53/report.md
      - "Ablation: smoothness weight": ablation_smooth/report.md
      - "Ablation: smoothness weight, 3 seeds": ablation_smooth_seeds/report.md
      - "Ablation: smoothness weight on the shipped setting": ablation_smooth_trial53/report.md
      - "Ablation: smoothness weight at 3 M steps": ablation_smooth_trial53_3M/report.md
      - "Ablation: observation history (frame_stack 4)": ablation_frame_stack/report.md
      - "Ablation: the setpoint rate as an input (5 seeds)": ablation_setpoint_rate/report.md
      - "Ablation: the setpoint rate for SAC, TD3 and RecurrentPPO": ablation_setpoint_rate_others/report.md
      - "Ablation: smoothness weight with the setpoint rate": ablation_rate_smooth/report.md
      - "Ablation: smoothness weight with the setpoint rate, train suite": ablation_rate_smooth_train/report.md
      - "Diagnostic: what drives the fins' dither at a hold": diag_hold_dither/report.md
      - "Ablation: the velocity low-pass (5 seeds)": ablation_velocity_lowpass/report.md
      - "Ablation: the velocity low-pass, train suite": ablation_velocity_lowpass_train/report.md
      - "Ablation: the low-pass time constant, 0.08 s against 0.15 s (2 seeds)": ablation_lowpass_tau/report.md
      - "Ablation: the low-pass time constant, train suite": ablation_lowpass_tau_train/report.md
      - Paper reproduction: paper/metrics.md
