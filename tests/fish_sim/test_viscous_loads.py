"""Loads and sensors of the viscous solver, and the divergence after a step with bodies.

A cylinder (D = 0.1 m, 12 cells) in a slip-walled channel 8 D x 4 D at Re = 100, a few convective times
after an impulsive start: the flow is still symmetric, so the lift and moment vanish and the physics of
the front stagnation point and the accelerated sides is plain.
"""

import math

import pytest
import torch

from fish_sim.physics.viscous import Body, Boundaries, Circle, Fixed, FluidParams, Grid, ViscousFlow, heave

D, RHO, U = 0.1, 1000.0, 1.0
Q = 0.5 * RHO * U**2  # dynamic pressure [Pa]
X0, Y0 = 0.25, 0.2


@pytest.fixture(scope="module")
def stream():
    torch.set_num_threads(1)
    g = Grid(96, 48, D / 12, dtype=torch.float64)
    body = Body(Circle(D / 2), Fixed((X0, Y0, 0.0)), name="cylinder")
    flow = ViscousFlow(g, Boundaries.channel(U), FluidParams(nu=U * D / 100, density=RHO), bodies=[body])
    converged = []
    while flow.time < 1.0 * D / U:  # one convective time
        flow.step()
        converged += [s.converged for s in flow.stats.poisson]
    flow.all_converged = all(converged)
    return flow


def test_cylinder_in_a_stream_has_positive_drag_and_no_lift_while_symmetric(stream):
    load = stream.bodies[0].load
    cd, cl = load.fx / (Q * D), load.fy / (Q * D)
    # Re 100, 25 % blockage: Cd about 1.5-2 (free stream 1.3-1.5); anything outside 0.8-5 is wrong
    assert 0.8 < cd < 5.0
    assert abs(cl) < 0.01 * cd
    assert abs(load.mz) < 0.01 * load.fx * D
    assert load.origin == pytest.approx((X0, Y0))


def test_surface_pressure_front_stagnation_above_the_rear_and_the_sides(stream):
    front, rear, top, bottom = stream.surface_pressure(0, [[-D / 2, 0.0], [D / 2, 0.0], [0.0, D / 2], [0.0, -D / 2]])
    p_up = float(stream.pressure_at(torch.tensor([X0 - 2 * D]), torch.tensor([Y0])))
    front, rear, top, bottom = float(front), float(rear), float(top), float(bottom)
    assert front > rear
    # Bernoulli along the stagnation streamline: the front gains up to one dynamic pressure over upstream
    assert 0.3 * Q < front - p_up < 1.2 * Q
    # the sides are where the flow is fastest: below the upstream pressure, and equal by symmetry
    assert top < p_up - 0.5 * Q
    assert top == pytest.approx(bottom, abs=1e-3 * Q)  # to the Poisson tolerance (red-black order)
    # extrapolated back to the wall, the front sensor reads more: pressure rises towards the stagnation point
    raw = float(stream.surface_pressure(0, [[-D / 2, 0.0]], extrapolate=False)[0])
    assert p_up < raw < front
    # the surface sensors sample the fluid, not the body's interior
    fp = stream.footprint(0)
    assert fp is stream.bodies[0].footprint


def test_sampled_velocity_and_vorticity_are_physical(stream):
    u, v = stream.velocity_at(torch.tensor([0.02, X0, X0 + D]), torch.tensor([Y0, Y0, Y0 + D]))
    assert float(u[0]) == pytest.approx(U, rel=0.1) and abs(float(v[0])) < 0.05 * U  # near the inlet
    assert abs(float(u[1])) < 0.05 * U  # inside the body the fluid is at rest
    assert float(u[2]) > U  # beside the cylinder the blocked stream speeds up
    h = 0.6 * D
    w = stream.vorticity_at(torch.tensor([X0, X0, X0 + D]), torch.tensor([Y0 + h, Y0 - h, Y0]))
    # above the cylinder u grows away from the wall: clockwise (negative) vorticity, mirrored below
    assert float(w[0]) < 0 and float(w[0]) == pytest.approx(-float(w[1]), rel=1e-3)
    assert abs(float(w[2])) < 1e-3 * abs(float(w[0]))  # and none on the symmetry line
    assert stream.vorticity().shape == (96, 48)
    uc, vc = stream.cell_velocity()
    assert uc.shape == (96, 48) and torch.isfinite(vc).all()


def test_divergence_after_a_step_with_a_fixed_body_is_below_the_poisson_tolerance(stream):
    assert stream.all_converged
    div = float(stream.divergence().abs().max()) * stream.grid.dx / U
    assert div <= stream.fluid.poisson_tol * 1.0001


def test_divergence_after_a_step_without_a_body():
    g = Grid(32, 16, D / 8, dtype=torch.float64)

    def initial(x, y):  # a divergent start: the projection must clean it up
        return 1.0 + 0.3 * torch.sin(2 * math.pi * x / 0.4), 0.2 * torch.cos(2 * math.pi * y / 0.2)

    flow = ViscousFlow(g, Boundaries.channel(U, slip=False), FluidParams(nu=1e-3, density=RHO), initial=initial)
    for _ in range(3):
        flow.step()
        assert all(s.converged for s in flow.stats.poisson)
        assert float(flow.divergence().abs().max()) * g.dx / U <= flow.fluid.poisson_tol * 1.0001


def test_body_in_fluid_at_rest_feels_nothing():
    g = Grid(32, 32, D / 8, dtype=torch.float64)
    body = Body(Circle(D / 2), Fixed((0.2, 0.2, 0.0)))
    flow = ViscousFlow(g, Boundaries(), FluidParams(nu=1e-3, density=RHO), bodies=[body])
    for _ in range(3):
        flow.step()
    load = body.load
    assert abs(load.fx) < 1e-9 and abs(load.fy) < 1e-9 and abs(load.mz) < 1e-9
    assert float(flow.u.abs().max()) < 1e-12


def test_heaving_cylinder_feels_its_added_mass():
    """y = A cos(w t) in still water, KC = 0.3: the fluid force is -m_a a with m_a = rho pi D^2 / 4 in free
    fluid; the 4 D box raises that by about 13 % (concentric cylinders: (Ro^2 + R^2) / (Ro^2 - R^2))."""
    box, amp, w = 0.4, 0.05 * D, 2 * math.pi
    law = heave(amp, w, pose=(box / 2, box / 2, 0.0), phase=math.pi / 2)
    body = Body(Circle(D / 2), law)
    flow = ViscousFlow(Grid(32, 32, box / 32, dtype=torch.float64), Boundaries(),
                       FluidParams(nu=1e-6, density=RHO, max_dt=1 / 40, reference_speed=amp * w), bodies=[body])
    m_a = RHO * math.pi * D**2 / 4
    flow.step()
    accel = -amp * w**2 * math.cos(w * flow.time)
    ratio = body.load.fy / (-m_a * accel)
    assert 0.95 < ratio < 1.3
    assert abs(body.load.fx) < 1e-6 * abs(body.load.fy)


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_pressure_is_relative_to_the_domain_mean(dtype):
    """solver.py's docstring: pressure relative to the domain's mean (the Neumann problem fixes no level).
    Bug: nothing removes the level, so the warm-started potential drifts (in float32 at once: the mean
    of p is several times its spread after one step), which also lifts float32's round-off floor above the
    Poisson tolerance (test_viscous_coupling's float32 test)."""
    g = Grid(32, 16, D / 4, dtype=dtype)
    body = Body(Circle(D / 2), Fixed((X0, Y0, 0.0)))
    flow = ViscousFlow(g, Boundaries.channel(U), FluidParams(nu=1e-3, density=1.0), bodies=[body])
    for _ in range(3):
        flow.step()
        fluid = flow.poisson.levels[0].fluid
        p = g.interior(flow.p)
        mean = float((p * fluid).sum() / fluid.sum())
        spread = float(((p - mean) * fluid).abs().max())
        assert abs(mean) < 1e-3 * spread
