"""The resampling window of the wake classifier node."""

import numpy as np
import pytest

from fish_sensing.wake.window import Added, SampleWindow


def feed(win, times, f):
    return [win.add(t, f(t)) for t in times]


def test_30_hz_samples_pass_through_unchanged():
    win = SampleWindow(2, length=150, rate=30.0)
    t = 4.0 + np.arange(200) / 30.0
    rng = np.random.default_rng(0)
    vals = rng.normal(size=(200, 2))
    for ti, v in zip(t, vals):
        assert win.add(ti, v) is Added.ACCEPTED
    assert win.full and len(win) == 150
    np.testing.assert_allclose(win.window(), vals[-150:].T, atol=1e-12)
    assert win.end_time == pytest.approx(t[-1])


@pytest.mark.parametrize("rate_in", [50.0, 100.0, 23.0])
def test_other_rates_are_resampled_to_30_hz(rate_in):
    win = SampleWindow(1, length=150, rate=30.0)
    feed(win, 1.0 + np.arange(int(7 * rate_in)) / rate_in, lambda t: [3.0 * t - 1.0])  # linear: exact
    assert win.full
    end = win.end_time
    grid = end - np.arange(149, -1, -1) / 30.0
    np.testing.assert_allclose(win.window()[0], 3.0 * grid - 1.0, atol=1e-9)
    assert np.allclose(np.diff(grid), 1 / 30.0)


def test_gap_and_backward_jump_restart_the_window():
    win = SampleWindow(1, length=10, rate=30.0, max_gap=0.5)
    feed(win, np.arange(20) / 30.0, lambda t: [t])
    assert win.full
    assert win.add(20 / 30.0 + 0.6, [0.0]) is Added.RESTARTED_GAP
    assert len(win) == 1 and not win.full
    feed(win, 20 / 30.0 + 0.6 + np.arange(1, 12) / 30.0, lambda t: [t])
    assert win.full
    assert win.add(0.1, [0.0]) is Added.RESTARTED_JUMP
    assert len(win) == 1 and win.restarts == 2
    assert win.add(0.1, [5.0]) is Added.DUPLICATE


def test_non_finite_and_malformed_samples_are_refused_without_losing_the_window():
    win = SampleWindow(2, length=5, rate=30.0)
    feed(win, np.arange(5) / 30.0, lambda t: [t, -t])
    before = win.window().copy()
    assert win.add(6 / 30.0, [np.nan, 1.0]) is Added.REFUSED_NONFINITE
    assert win.add(np.inf, [1.0, 1.0]) is Added.REFUSED_NONFINITE
    assert win.add(6 / 30.0, [1.0]) is Added.REFUSED_SHAPE
    np.testing.assert_array_equal(win.window(), before)
    assert win.add(6 / 30.0, [1.0, 2.0]) is Added.ACCEPTED  # one grid point interpolated across the refusal
    assert len(win) == 5 and win.end_time == pytest.approx(6 / 30.0)


def test_bad_construction_is_refused():
    with pytest.raises(ValueError, match="rate"):
        SampleWindow(1, rate=0.0)
    with pytest.raises(ValueError, match="max_gap"):
        SampleWindow(1, rate=30.0, max_gap=0.01)
    with pytest.raises(ValueError, match="n_channels"):
        SampleWindow(0)
    with pytest.raises(ValueError, match="of 150"):
        SampleWindow(1).window()
