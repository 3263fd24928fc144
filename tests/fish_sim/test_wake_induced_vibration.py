"""Table 6.1's summary of a record (fish_sim.wake_induced_vibration) on signals with known answers."""

import math

import numpy as np
import pytest

from fish_sim.wake_induced_vibration import dominant_frequency, power_balance, power_bound, summarize


def test_summary_of_a_settled_sinusoidal_response():
    t = np.arange(0.0, 200.0, 0.1)
    f = 0.1152
    y = 0.3 + 0.59 * np.sin(2 * math.pi * f * t) * np.minimum(1.0, t / 50.0)  # grows, then settles
    cl = 0.9 * np.sin(2 * math.pi * f * t + 1.0)
    cd = 0.71 + 0.05 * np.sin(4 * math.pi * f * t)
    r = summarize(t, y, cd, cl, window=60.0, diameter=2.0, speed=1.0)
    assert r.ymax_d == pytest.approx(0.59 / 2.0, rel=2e-3)  # the offset 0.3 is not an excursion
    assert r.cl_rms == pytest.approx(0.9 / math.sqrt(2), rel=2e-2)
    assert r.cd_avg == pytest.approx(0.71, abs=2e-3)
    assert r.fy == pytest.approx(f * 2.0, rel=1e-2) and r.f_cl == pytest.approx(f * 2.0, rel=1e-2)


def test_dominant_frequency_between_spectral_lines_and_of_no_oscillation():
    t = np.arange(0.0, 77.0, 0.05)
    assert dominant_frequency(t, np.cos(2 * math.pi * 0.173 * t)) == pytest.approx(0.173, rel=5e-3)
    assert math.isnan(dominant_frequency(t, np.full_like(t, 2.0)))


def test_a_window_longer_than_the_record_is_refused():
    t = np.linspace(0.0, 10.0, 101)
    with pytest.raises(ValueError, match="window"):
        summarize(t, t, t, t, window=20.0)


def test_simulate_measures_y_from_the_springs_rest_position_not_the_release_point():
    """A cylinder released 0.5 D off its rest position starts at y = 0.5 D (and has barely moved after a
    few steps), so a released run's mean position is its true offset in the wake."""
    from fish_sim.wake_induced_vibration import simulate

    rec = simulate({"U_star": 9.0, "y0": 0.5, "cells_per_d": 6, "length": 12.0, "width": 6.0, "upstream": 4.0,
                    "compile": False, "n_surface": 4}, 0.3)
    assert len(rec["t"]) >= 3
    assert abs(rec["y"][0] - 0.5) < 0.02  # (the old reference point, the release position, gave about 0)


def test_power_balance_of_a_damper_driven_exactly_by_its_lift():
    """Lift = c ẏ + a part in phase with y (does no work): ratio 1; twice the lift: 2."""
    t = np.arange(0.0, 100.0, 0.01)
    w, c, q = 2 * math.pi * 0.12, 2.2, 0.5
    y = 0.4 * np.sin(w * t)
    cl = (c * 0.4 * w * np.cos(w * t) + 3.0 * y) / q
    assert power_balance(t, y, cl, c, q, 50.0) == pytest.approx(1.0, rel=1e-3)
    assert power_balance(t, y, 2 * cl, c, q, 50.0) == pytest.approx(2.0, rel=1e-3)
    with pytest.raises(ValueError, match="damping"):
        power_balance(t, y, cl, 0.0, q, 50.0)


def test_power_balance_counts_whole_cycles_when_the_damper_is_light():
    """A window of 5.6 cycles and a lift mostly in phase with y (a stiff spring, a light damper): over the
    part cycle that share would do work several times the damper's; over whole cycles the ratio is 1."""
    t = np.arange(0.0, 100.0, 0.01)
    w, c, q = 2 * math.pi * 0.12, 0.01, 0.5
    y = 0.4 * np.sin(w * t + 0.3)
    cl = (c * 0.4 * w * np.cos(w * t + 0.3) + 30.0 * y) / q
    window = 5.6 / 0.12
    k = t >= t[-1] - window
    yd = np.gradient(y, t)
    assert abs(np.mean(q * cl[k] * yd[k]) / np.mean(c * yd[k] ** 2) - 1.0) > 1.0  # the part cycle's error
    assert power_balance(t, y, cl, c, q, window) == pytest.approx(1.0, rel=1e-3)


def test_power_bound_is_one_for_a_resonant_row_whose_lift_all_goes_into_the_damper():
    m_star, zeta, u_star, f = 10.0, 0.2, 9.0, 1 / 9.0
    m = m_star * math.pi / 4
    c = 2 * zeta * math.sqrt(m * (2 * math.pi * f) ** 2 * m)
    y_amp = 0.3
    cl_amp = c * 2 * math.pi * f * y_amp / 0.5  # the lift amplitude the damper needs
    assert power_bound(y_amp, f, cl_amp / math.sqrt(2), m_star, zeta, u_star) == pytest.approx(1.0, rel=1e-9)
    assert power_bound(y_amp, f, cl_amp / math.sqrt(2), m_star, zeta / 2, u_star) == pytest.approx(2.0, rel=1e-9)
