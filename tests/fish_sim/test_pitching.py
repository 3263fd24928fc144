"""The rate-limited square-wave pitching law of the upstream foil (eq. 4.1)."""

import math

import numpy as np
import pytest

from fish_sim.physics.pitching import PitchingLaw, PitchingMotion, strouhal


@pytest.fixture
def motion():
    return PitchingMotion(PitchingLaw(amplitude_deg=30.0, period=2.0, seed=4))


def test_rate_and_acceleration_stay_within_the_servo_limits(motion):
    t = np.linspace(0.0, 40.0, 40001)
    theta, rate, acc = motion(t)
    assert np.max(np.abs(rate)) <= math.radians(200.0) * (1 + 1e-12)
    assert np.max(np.abs(rate)) > 0.99 * math.radians(200.0)  # the limit is actually reached
    assert np.max(np.abs(acc)) <= math.radians(6000.0) * (1 + 1e-12)
    # The rate is the derivative of the angle (finite differences agree).
    fd = np.gradient(theta, t)
    assert np.max(np.abs(fd - rate)) < 0.02 * math.radians(200.0)


def test_plateaus_are_near_the_nominal_amplitude_and_period(motion):
    t = np.arange(0.0, 200.0, 1.0 / 30.0)
    theta, _, _ = motion(t)
    peaks = np.abs(motion.levels[1:60])
    assert np.mean(peaks) == pytest.approx(math.radians(30.0), rel=0.02)
    assert 0.005 < np.std(peaks) / np.mean(peaks) < 0.06  # jitter is present but small
    spectrum = np.abs(np.fft.rfft(theta - theta.mean()))
    f = np.fft.rfftfreq(t.size, 1.0 / 30.0)
    assert f[np.argmax(spectrum)] == pytest.approx(0.5, rel=0.03)


def test_same_seed_same_motion_other_seed_differs():
    t = np.linspace(0.0, 30.0, 3001)
    a = PitchingMotion(PitchingLaw(20.0, 1.5, seed=1))(t)[0]
    b = PitchingMotion(PitchingLaw(20.0, 1.5, seed=1))(t)[0]
    c = PitchingMotion(PitchingLaw(20.0, 1.5, seed=2))(t)[0]
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_bad_parameters_name_the_field():
    with pytest.raises(ValueError, match="period"):
        PitchingLaw(20.0, -1.0)
    with pytest.raises(ValueError, match="amplitude_deg"):
        PitchingLaw(float("nan"), 1.0)


def test_strouhal_number_of_eq_4_3():
    # f = 0.5 Hz, L = 4 cm, theta_M = 30 deg, u = 10 cm/s: St = 2 * 0.5 * 0.04 * 0.5 / 0.1 = 0.2
    assert strouhal(2.0, 0.10, 0.04, math.radians(30.0)) == pytest.approx(0.2)
