"""The throughput report: ratios and the first-use rows come out of the measured figures."""

from __future__ import annotations

from buv_gym.cli.bench import format_report


def test_report_ratios_and_first_use_rows():
    res = {
        "repeats": 3,
        "single": {"BUVDepth-v0": 50_000.0, "Pendulum-v1": 40_000.0},
        "vector": {1024: {"BUVDepth-v0": 2_000_000.0, "CartPole-v1": 10_000_000.0}},
        "vector_episodes": {"BUVDepth-v0": 1_000_000.0, "CartPole-v1": 8_000_000.0},
        "render_fps": 540.5,
        "suite_seconds": 12.5,
        "suite_seeds": 5,
        "peak_rss_mb_n4096": 190.0,
        "first_use_s": {
            "cold single env": 7.9,
            "cached single env": 0.6,
            "cold vector env": 4.6,
            "cached vector env": 0.0,
            "cold vector env alone": 12.1,
        },
        "ppo_fps": {
            "native x32": 20_000.0,
            "DummyVecEnv x8": 5_000.0,
            "SubprocVecEnv x8": 3_000.0,
            "DummyVecEnv x32": 9_000.0,
        },
        "profile": {"gym.make step": 19.0},
        "vector_profile_n1024": {"vector env step": 490.0, "kernel on 2 threads": 400.0},
    }
    text = format_report(res)
    assert "| 50,000 | Pendulum-v1 40,000 | 1.25 |" in text
    assert "| native vector env N=1024, env-steps/s | 2,000,000 | CartPole-v1 10,000,000 | 0.200 |" in text
    assert "noise refills included), env-steps/s | 1,000,000 | CartPole-v1 8,000,000 | 0.125 |" in text
    assert "single env 7.9 / 0.6" in text and "+ threaded vector env 4.6 / 0.0" in text
    assert "(N=512, empty cache), s | 12.1 |" in text
    assert "| native x32: 20,000 | DummyVecEnv x8: 5,000 | 4.00 |" in text
    assert "frames/s | 540 | a video of the episode: 2.0 s |" in text
    assert "| vector env step | 490.0 |" in text and "| kernel on 2 threads | 400.0 |" in text
