"""Fluid-body coupling of the viscous solver: free springs in still fluid and in a stream, at low mass ratio.

A cylinder of diameter D = 0.1 m in water (rho = 1000) on coarse grids (8 cells per D).  The checks are
physical: the in-fluid natural frequency sqrt(k / (m + m_a)) with the potential-flow added mass
m_a = rho pi D^2 / 4, bounded motion where the added-mass stabilisation is on, and the plain explicit
coupling (no estimate) failing at a mass ratio well below one, as solver.py's docstring says it must.
"""

import math

import numpy as np
import pytest
import torch

from fish_sim.physics.viscous import (
    Body,
    Boundaries,
    Circle,
    FluidParams,
    Grid,
    SimulationDiverged,
    TorsionalSpring,
    TransverseSpring,
    ViscousFlow,
    naca4,
)

D, RHO = 0.1, 1000.0
M_D = RHO * math.pi * D**2 / 4  # displaced mass per unit span, = the circle's potential-flow added mass


def still_spring(mass_ratio, added_mass, y0=0.05 * D, sub_iterations=1, n=32, box=0.4):
    """A cylinder on a spring of 1 Hz (in vacuum) in a closed box of still water, released from y0."""
    m = mass_ratio * M_D
    k = m * (2 * math.pi) ** 2
    period = 2 * math.pi / math.sqrt(k / (m + M_D))
    motion = TransverseSpring(m, k, 0.0, pose=(box / 2, box / 2, 0.0), added_mass=added_mass, y0=y0)
    body = Body(Circle(D / 2), motion, name="cylinder")
    fluid = FluidParams(nu=1e-6, density=RHO, max_dt=period / 40, sub_iterations=sub_iterations,
                        reference_speed=2 * math.pi / period * y0)
    flow = ViscousFlow(Grid(n, n, box / n, dtype=torch.float64), Boundaries(), fluid, bodies=[body])
    return flow, motion, period


def run(flow, motion, steps, qs=None):
    ts, qs = [flow.time], ([] if qs is None else qs)
    qs.append(motion.q)
    for _ in range(steps):
        flow.step()
        ts.append(flow.time)
        qs.append(motion.q)
    return np.array(ts), np.array(qs)


def zero_crossings(ts, qs):
    return [ts[i] - qs[i] * (ts[i + 1] - ts[i]) / (qs[i + 1] - qs[i])
            for i in range(len(qs) - 1) if qs[i] * qs[i + 1] < 0 or (qs[i] != 0 and qs[i + 1] == 0)]


def test_spring_in_still_fluid_oscillates_at_the_added_mass_frequency_and_decays():
    """m* = 1: the fluid doubles the inertia, so the period is sqrt(2) times the vacuum period (1 s)."""
    y0 = 0.05 * D
    flow, motion, period = still_spring(1.0, M_D, y0=y0, n=64)  # 16 cells per D: the load's band error is O(dx)
    ts, qs = run(flow, motion, 42)  # a little over one period
    zc = zero_crossings(ts, qs)
    assert len(zc) == 2
    half = zc[1] - zc[0]
    # the box (4 D wide) confines the flow and adds some 10 % to m_a: within 10 % of the unconfined value
    assert half == pytest.approx(period / 2, rel=0.10)
    assert half > 1.25 * 0.5  # and clearly not the vacuum half period of 0.5 s
    # it swings through to the other side and comes back, losing a little to the (small) viscous damping
    trough = -qs.min()
    assert 0.6 * y0 < trough < y0
    assert np.all(np.abs(qs) <= y0 * (1 + 1e-9))
    assert np.all(np.isfinite([flow.bodies[0].load.fx, flow.bodies[0].load.fy]))


def test_explicit_coupling_diverges_at_low_mass_ratio_and_the_estimate_keeps_it_bounded():
    """m* = 0.2: the explicit coupling's contraction factor m_a / m = 5 blows it up within a few steps;
    with the added-mass estimate the same set-up simply starts to oscillate."""
    y0 = 0.05 * D
    flow, motion, _ = still_spring(0.2, 0.0, y0=y0)
    qs = []
    # SimulationDiverged, or (the bug of the test below) the ValueError of a body thrown out of the box
    with pytest.raises((SimulationDiverged, ValueError)):
        run(flow, motion, 15, qs)
    assert len(qs) < 15 and max(abs(q) for q in qs) > 10 * y0
    flow, motion, _ = still_spring(0.2, M_D, y0=y0)
    _, qs = run(flow, motion, 15)
    assert np.all(np.abs(qs) <= y0 * (1 + 1e-9))
    assert qs[-1] < 0.9 * y0  # the spring has pulled it back towards rest


def test_sub_iterations_converge_the_partitioned_coupling():
    """More sub-iterations change the trajectory of a well-stabilised case only a little."""
    y0 = 0.05 * D
    flow1, motion1, _ = still_spring(1.0, M_D, y0=y0, sub_iterations=1)
    flow3, motion3, _ = still_spring(1.0, M_D, y0=y0, sub_iterations=3)
    _, q1 = run(flow1, motion1, 8)
    _, q3 = run(flow3, motion3, 8)
    assert len(flow3.stats.poisson) == 1 + 3  # the predictor's solve and one per corrector pass
    assert np.max(np.abs(q1 - q3)) < 0.01 * y0
    assert q3[-1] < 0.95 * y0


def viv(mass_ratio, added_mass, y0, dtype=torch.float64):
    """A cylinder free across a Re = 100 stream on a spring of U* = 5, in a channel 8 D x 4 D."""
    speed = 1.0
    r = TransverseSpring.reduced(mass_ratio, 0.0, 5.0, D, speed, density=RHO)
    motion = TransverseSpring(r.m, r.k, r.c, pose=(0.25, 0.2, 0.0), added_mass=added_mass, y0=y0)
    body = Body(Circle(D / 2), motion, name="cylinder")
    g = Grid(64, 32, D / 8, dtype=dtype)
    flow = ViscousFlow(g, Boundaries.channel(speed), FluidParams(nu=speed * D / 100, density=RHO), bodies=[body])
    return flow, motion


def test_cylinder_at_unit_mass_ratio_on_a_spring_in_a_stream_stays_bounded():
    y0 = 0.1 * D
    flow, motion = viv(1.0, M_D, y0)
    ts, qs = run(flow, motion, 50)
    assert np.all(np.isfinite(qs))
    assert np.max(np.abs(qs)) < 0.5 * D  # VIV never exceeds about one diameter; this is a start-up
    # the in-fluid period is sqrt(2) x 0.5 s: by 0.2 s the spring has pulled it most of the way back
    assert ts[-1] > 0.2 and qs[-1] < 0.5 * y0
    load = flow.bodies[0].load
    assert math.isfinite(load.fy) and load.fx > 0  # the stream drags it downstream
    assert torch.isfinite(flow.u).all() and torch.isfinite(flow.p).all()


def test_a_spring_body_thrown_out_of_the_domain_is_a_divergence_not_bad_input():
    """Bug: the explicit coupling at m* = 0.2 throws the cylinder across the channel within ten steps;
    body.measure then raises the input check's ValueError ('outside the domain') from inside step(),
    where a blow-up should raise SimulationDiverged with what and when."""
    flow, motion = viv(0.2, 0.0, 0.0)
    with pytest.raises(SimulationDiverged):
        run(flow, motion, 20)


def test_float32_poisson_meets_its_tolerance_with_a_moving_body():
    """Bug: the projection never pins the pressure's free constant (the Neumann problem's null space), so in
    float32 the warm-started potential drifts to |x| ~ 20 within a few steps (the pressure's mean to
    -1e5 Pa here), its round-off floor rises above the tolerance, and every predictor solve then runs all
    40 V-cycles (a tenfold slow-down) and is accepted unconverged (solver.py lets 50 x tol pass)."""
    flow, motion = viv(1.0, M_D, 0.1 * D, dtype=torch.float32)
    for _ in range(5):
        flow.step()
        assert all(s.converged for s in flow.stats.poisson), flow.stats.poisson


def foil_on_a_torsional_spring(added):
    """A NACA 0012 of chord 0.1 m (16 cells) pinned at its leading edge in still water, released at 0.2 rad."""
    chord = 0.1
    shape = naca4("0012", chord=chord, n_points=60, leading_edge_at_origin=True)
    v = shape.vertices
    x, y = v[:, 0], v[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y1 - x1 * y
    inertia = RHO * abs(((y * y + y * y1 + y1 * y1) * cr).sum() + ((x * x + x * x1 + x1 * x1) * cr).sum()) / 12
    added_est = RHO * math.pi * (chord / 2) ** 4 * (1 / 8 + 1)  # the plate about its leading edge (motion.py)
    k = (inertia + added_est) * (2 * math.pi) ** 2  # about 1 Hz in the fluid
    motion = TorsionalSpring(inertia, k, 0.0, pivot=(0.25, 0.15), theta_rest=0.0,
                             added_inertia=added_est if added else 0.0, theta0=0.2)
    body = Body(shape, motion, name="foil")
    g = Grid(64, 48, chord / 16, dtype=torch.float64)
    flow = ViscousFlow(g, Boundaries(), FluidParams(nu=1e-5, density=RHO, max_dt=1 / 40, reference_speed=0.2),
                       bodies=[body])
    return flow, motion, inertia, added_est


def test_pinned_foil_on_a_torsional_spring_returns_towards_its_rest_angle():
    flow, motion, inertia, added = foil_on_a_torsional_spring(True)
    assert added > 5 * inertia  # a unit-density foil: the fluid's inertia dominates
    ts, th = run(flow, motion, 10)
    assert np.all(np.diff(th) < 0)  # it swings back monotonically from 0.2 rad ...
    assert th[-1] < 0.1  # ... and has covered more than half the way to rest in a quarter period (0.25 s)
    # the pivot stays put
    kin = flow.bodies[0].kin
    assert flow.bodies[0].to_world([[0.0, 0.0]], kin)[0].tolist() == pytest.approx([0.25, 0.15], abs=1e-12)
    assert kin.pose[2] == pytest.approx(th[-1])


def test_pinned_foil_without_the_added_inertia_estimate_blows_up():
    flow, motion, _, _ = foil_on_a_torsional_spring(False)
    with pytest.raises(SimulationDiverged):
        run(flow, motion, 30)
