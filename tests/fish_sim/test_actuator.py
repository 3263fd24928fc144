"""Torque handling of the drivers: hold, clamp, refuse non-finite, time out."""

import math

from fish_sim.actuator import TorqueInput


def test_holds_clamps_refuses_and_times_out():
    act = TorqueInput(limit=2.0, timeout=0.5)
    assert act.torque(0.0) == 0.0  # nothing received yet
    assert act.command(1.5, now=1.0) is None
    assert act.torque(1.4) == 1.5  # held
    assert act.command(9.0, now=1.4) is None
    assert act.torque(1.5) == 2.0 and act.stats.clamped == 1
    reason = act.command(math.nan, now=1.6)
    assert "non-finite" in reason and act.stats.refused_non_finite == 1
    assert act.torque(1.7) == 2.0  # a refused command changes nothing
    assert act.command(-math.inf, now=1.7) is not None
    assert act.torque(1.85) == 2.0  # last accepted at 1.4: still fresh
    assert act.torque(1.95) == 0.0 and act.timed_out and act.stats.timeouts == 1
    assert act.torque(2.5) == 0.0 and act.stats.timeouts == 1  # one timeout, counted once
    act.command(-0.5, now=3.0)
    assert act.torque(3.1) == -0.5 and not act.timed_out
