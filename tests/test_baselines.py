"""The paper's PID and SMC as policies: equations, interface, batching, bad gains."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from baselines import PID, SMC
from buv_gym import ENV_ID
from buv_gym.envs.task import OBS_NAMES

E = OBS_NAMES.index("depth_error")


def obs_with_error(e):
    o = np.zeros(len(OBS_NAMES), dtype=np.float32)
    o[E] = e
    return o


def freq_of(action):
    return 3.0 * (np.asarray(action) + 1.0) / 2.0


def test_pid_is_eq17_per_step_without_dt():
    pid = PID()
    errors = [0.004, 0.003, 0.0035, -0.001]
    total, prev = 0.0, errors[0]
    for k, e in enumerate(errors):
        a, state = pid.predict(obs_with_error(e), episode_start=np.array([k == 0]))
        total += e
        u = 286 * e + 0.11 * total + 24 * (e - prev)
        prev = e
        assert state is None
        assert freq_of(a)[0] == pytest.approx(np.clip(u, 0, 3), abs=1e-5)


def test_smc_is_eqs18_to_20():
    smc = SMC()
    seq = [1.0, 0.9995, 0.99, 0.9901, 0.99015]
    prev = seq[0]
    for e in seq:
        a, _ = smc.predict(obs_with_error(e))
        s = np.clip((0.021 * e + (e - prev)) / 0.001, -1, 1)
        prev = e
        assert freq_of(a)[0] == pytest.approx(np.clip(3 * s, 0, 3), abs=1e-5)


def test_output_limited_to_0_3_hz_and_action_range():
    for ctrl in (PID(), SMC()):
        for e in (-5.0, 5.0):
            a, _ = ctrl.predict(obs_with_error(e))
            assert -1.0 <= a[0] <= 1.0
        assert freq_of(ctrl.predict(obs_with_error(5.0))[0])[0] == pytest.approx(3.0)
        assert freq_of(ctrl.predict(obs_with_error(-5.0))[0])[0] == pytest.approx(0.0)


def test_episode_start_resets_memory():
    pid = PID(kp=0, ki=1.0, kd=0)
    for _ in range(3):
        pid.predict(obs_with_error(1.0))
    a, _ = pid.predict(obs_with_error(1.0), episode_start=np.array([True]))
    assert freq_of(a)[0] == pytest.approx(1.0)


def test_anti_windup_option_stops_integrating_when_saturated():
    plain, aw = PID(), PID(anti_windup=True)
    for _ in range(100):
        plain.predict(obs_with_error(1.0))
        aw.predict(obs_with_error(1.0))
    assert plain._error_sum[0] == pytest.approx(100.0)
    assert aw._error_sum[0] == 0.0


def test_independent_fins_action_dim():
    a, _ = SMC(action_dim=2).predict(obs_with_error(1.0))
    assert a.shape == (2,) and a[0] == a[1]


@pytest.mark.parametrize("cls", [PID, SMC])
def test_batched_controller_on_vector_env_equals_single_envs(cls):
    """One controller on a batch of 3 sub-envs acts exactly as 3 controllers on 3 single envs."""
    n, seed, steps = 3, 5, 400
    kwargs = dict(scenario="random_steps", current_speed=None, current_direction=None, depth_noise_std=0.002)
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    envs = [gym.make(ENV_ID, **kwargs) for _ in range(n)]
    batched, singles = cls(), [cls() for _ in range(n)]
    v_obs, _ = venv.reset(seed=seed)
    s_obs = [e.reset(seed=seed + i)[0] for i, e in enumerate(envs)]
    start = True
    for _ in range(steps):
        v_act, _ = batched.predict(v_obs, episode_start=np.full(n, start))
        v_obs, *_ = venv.step(v_act)
        for i, env in enumerate(envs):
            a, _ = singles[i].predict(s_obs[i], episode_start=np.array([start]))
            np.testing.assert_array_equal(v_act[i], a)
            s_obs[i], *_ = env.step(a)
            np.testing.assert_array_equal(v_obs[i], s_obs[i])
        start = False
    assert len({float(d) for d in v_obs[:, 0]}) == n  # the sub-envs really differ


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: SMC(phi=-0.001), "phi must be > 0"),
        (lambda: SMC(phi=0.0), "phi must be > 0"),
        (lambda: SMC(lam=float("nan")), "lam must be finite"),
        (lambda: SMC(k_s="3"), "k_s must be a number"),
        (lambda: PID(kp=-1.0), "kp must be >= 0"),
        (lambda: PID(ki=float("inf")), "ki must be finite"),
        (lambda: PID(anti_windup=1), "anti_windup must be True, False or one of"),
        (lambda: PID(action_dim=3), "action_dim"),
    ],
)
def test_invalid_gains_raise(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_predict_rejects_wrong_observation_shape():
    with pytest.raises(ValueError, match="observation must have shape"):
        PID().predict(np.zeros(4))


def _obs(e: float) -> np.ndarray:
    o = np.zeros(10, dtype=np.float32)
    o[1] = e
    return o


def test_pid_derivative_filter_and_back_calculation_by_hand():
    from baselines import PID

    a = 0.1 / (0.1 + 1 / 18)
    pid = PID(kp=0.0, ki=0.0, kd=1.0, derivative_filter=0.1)
    pid.predict(_obs(0.0), episode_start=np.array([True]))
    pid.predict(_obs(1.0))
    assert pid.last_frequency[0] == pytest.approx((1 - a) * 1.0)  # D = a * 0 + (1 - a) * 1
    pid.predict(_obs(1.0))
    assert pid.last_frequency[0] == pytest.approx(a * (1 - a))  # the difference is 0 now: D decays
    pid.predict(_obs(1.0), episode_start=np.array([True]))
    assert pid.last_frequency[0] == 0.0  # a new episode starts the filter afresh
    bc = PID(kp=10.0, ki=1.0, kd=0.0, anti_windup="back_calculation", kb=1.0)
    bc.predict(_obs(1.0), episode_start=np.array([True]))
    # u = 10 + 1 = 11 saturates at 3: the sum takes kb (3 - 11) / ki back, 1 - 8 = -7
    assert bc._error_sum[0] == pytest.approx(-7.0)
    bc.predict(_obs(1.0))
    assert bc.last_frequency[0] == pytest.approx(3.0) and bc._error_sum[0] == pytest.approx(-7.0)
    assert PID(anti_windup=True).anti_windup == "conditional" and PID().anti_windup == "none"
    assert repr(PID.paper()) == repr(PID())


def test_tuned_baselines_load_the_shipped_studies():
    import json
    from pathlib import Path

    from baselines import PID, SMC

    root = Path(__file__).resolve().parent.parent / "baselines" / "data" / "tuned"
    for cls, name in ((PID, "pid"), (SMC, "smc")):
        best = json.loads((root / f"{name}_study" / "best.json").read_text())
        c = cls.tuned()
        for k, v in best["params"].items():
            assert getattr(c, k) == v
        assert best["value"] < best["paper_value"]  # tuning beat the paper's gains on its objective
        assert best["trials_complete"] >= 60
