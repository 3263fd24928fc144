"""The Chaplygin sleigh of §2.3.1: limit cycles, straight mean path, batched = single."""

import math

import numpy as np
import pytest
import torch

from fish_sim.physics import sleigh

TWO_PI = 2.0 * math.pi


def _dominant_frequency(signal: np.ndarray, dt: float) -> float:
    """Frequency [rad/s] of the largest non-zero Fourier component."""
    spectrum = np.abs(np.fft.rfft(signal - signal.mean()))
    freqs = np.fft.rfftfreq(signal.size, dt) * TWO_PI
    return float(freqs[1 + np.argmax(spectrum[1:])])


@pytest.fixture(scope="module")
def forced_run():
    """tau = 0.8 sin t from rest, 100 periods, on the low-speed preset."""
    dt = TWO_PI / 400
    t, s, _ = sleigh.simulate(sleigh.preset("low_speed"), lambda t: 0.8 * math.sin(t), 100 * TWO_PI, dt)
    return t, s, dt


def test_u_converges_to_a_limit_cycle_at_twice_the_frequency_of_omega(forced_run):
    t, s, dt = forced_run
    per = 400  # samples per forcing period
    u, omega = s[:, 3], s[:, 4]
    # On the limit cycle the state repeats after one forcing period.
    last, prev = s[-1, 3:], s[-1 - per, 3:]
    assert np.max(np.abs(last - prev)) < 1e-8
    # ...which it did not do at the start (the test is not trivially true).
    assert np.max(np.abs(s[2 * per, 3:] - s[per, 3:])) > 1e-3
    tail = slice(-40 * per, None)
    w_omega = _dominant_frequency(omega[tail], dt)
    w_u = _dominant_frequency(u[tail], dt)
    assert w_omega == pytest.approx(1.0, rel=1e-3)
    assert w_u == pytest.approx(2.0 * w_omega, rel=1e-3)
    assert u[tail].mean() > 0.05  # it swims forward


def test_time_averaged_path_is_straight(forced_run):
    t, s, dt = forced_run
    per = 400
    periods = s[-40 * per :].reshape(40, per, 5)
    mean_xy = periods[:, :, :2].mean(axis=1)
    mean_heading = periods[:, :, 2].mean(axis=1)
    assert np.ptp(mean_heading[-20:]) < 1e-6
    # Period means lie on one line: residual of a straight fit tiny against the distance run.
    d = mean_xy - mean_xy.mean(axis=0)
    _, sv, _ = np.linalg.svd(d, full_matrices=False)
    assert sv[1] < 1e-6 * sv[0]
    assert np.linalg.norm(mean_xy[-1] - mean_xy[0]) > 1.0


def _random_batch(rng, n):
    params = [
        sleigh.SleighParams(
            m=rng.uniform(0.3, 1.5),
            I=rng.uniform(0.5, 1.5),
            b=rng.uniform(0.02, 0.3),
            c_u=rng.uniform(0.0, 0.1),
            c_omega=rng.uniform(0.0, 0.1),
        )
        for _ in range(n)
    ]
    states = rng.normal(0.0, 0.5, size=(n, 5))
    return params, states


def test_batched_numpy_and_torch_agree_with_single_to_1e12():
    rng = np.random.default_rng(7)
    n, steps, dt = 16, 500, 0.05
    params, states0 = _random_batch(rng, n)
    taus = rng.uniform(-1.0, 1.0, size=(steps, n))
    single = []
    for i in range(n):
        s = tuple(states0[i])
        for k in range(steps):
            s = sleigh.rk4_step(s, taus[k, i], dt, params[i])
        single.append(s)
    single = np.array(single)

    p = sleigh.params_batch(params, n)
    batch = states0.copy()
    for k in range(steps):
        batch = sleigh.rk4_step_batch(batch, taus[k], dt, p)

    model = sleigh.TorchSleighBatch(p)
    ts = torch.as_tensor(states0, dtype=torch.float64)
    for k in range(steps):
        ts = model.step(ts, torch.as_tensor(taus[k], dtype=torch.float64), dt)

    assert np.max(np.abs(single)) > 0.1
    assert np.max(np.abs(batch - single)) < 1e-12
    assert np.max(np.abs(ts.numpy() - single)) < 1e-12


def test_thousands_of_sleighs_step_together():
    n = 4096
    p = sleigh.params_batch(sleigh.preset("high_speed"), n)
    states = np.zeros((n, 5))
    taus = np.linspace(-1.0, 1.0, n)
    for _ in range(10):
        states = sleigh.rk4_step_batch(states, taus, 0.1, p)
    assert states.shape == (n, 5)
    assert np.all(np.isfinite(states))
    # Opposite torques give mirror-image motion.
    np.testing.assert_allclose(states[0, 4], -states[-1, 4], rtol=1e-12)


@pytest.mark.parametrize(
    "field,value", [("m", 0.0), ("I", -1.0), ("b", -0.1), ("c_u", float("nan")), ("c_omega", float("inf"))]
)
def test_bad_parameters_are_refused_naming_the_field(field, value):
    kwargs = dict(m=1.0, I=1.0, b=0.1, c_u=0.01, c_omega=0.01)
    kwargs[field] = value
    with pytest.raises(ValueError, match=rf"\b{field}\b"):
        sleigh.SleighParams(**kwargs)


def test_non_finite_torque_is_refused():
    p = sleigh.preset("low_speed")
    with pytest.raises(ValueError, match="torque"):
        sleigh.rk4_step((0.0,) * 5, float("nan"), 0.1, p)
    with pytest.raises(ValueError, match="torque"):
        sleigh.rk4_step_batch(np.zeros((2, 5)), np.array([0.0, np.inf]), 0.1, sleigh.params_batch(p, 2))


def test_unknown_preset_names_the_choices():
    with pytest.raises(ValueError, match="high_speed"):
        sleigh.preset("medium")
