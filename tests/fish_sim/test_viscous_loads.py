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
    assert abs(body.load.fx) < 1e-4 * abs(body.load.fy)  # symmetric but for the Poisson tolerance (2e-5)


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


# ---- the control volume's momentum balance (control_volume.py) on fields with exact answers -------------
def _field_grid():
    return Grid(40, 30, 0.01, origin=(-0.2, -0.15), dtype=torch.float64)


def test_control_volume_pressure_gradient_gives_minus_its_gradient_times_the_area():
    """p = a x + b y, fluid at rest: ∮ -p n ds = -(a, b) A exactly (the sides' midpoint rule is exact
    for linear p); the moment about the box's centre vanishes."""
    from fish_sim.physics.viscous import control_volume as cv

    g = _field_grid()
    xc, yc = g.axes("cell")
    X, Y = torch.meshgrid(xc.double(), yc.double(), indexing="ij")
    p = 3.0 * X - 2.0 * Y
    box = cv.box_around(g, (0.0, 0.0), 0.05, 2.0)
    area = (box.i1 - box.i0) * (box.j1 - box.j0) * g.dx**2
    centre = (g.origin[0] + ((box.i0 + box.i1) / 2 - 2) * g.dx, g.origin[1] + ((box.j0 + box.j1) / 2 - 2) * g.dx)
    fx, fy, mz = cv.surface_flux(box, g, g.zeros(), g.zeros(), p, 1e-3, RHO, centre)
    assert fx == pytest.approx(-3.0 * area, rel=1e-12)
    assert fy == pytest.approx(2.0 * area, rel=1e-12)
    assert abs(mz) < 1e-12


def test_control_volume_uniform_shear_and_uniform_stream_exert_nothing():
    """u = γ y (uniform shear: the stress is the same on opposite sides) and a uniform stream (momentum in
    = momentum out): no force and no moment on whatever the box holds."""
    from fish_sim.physics.viscous import control_volume as cv

    g = _field_grid()
    xu, yu = g.axes("u")
    box = cv.box_around(g, (0.01, -0.02), 0.04, 2.0)
    shear = (2.5 * yu.double()).view(1, -1).expand(g.shape).clone()
    for u, v in ((shear, g.zeros()), (g.zeros() + 1.5, g.zeros() - 0.5)):
        fx, fy, mz = cv.surface_flux(box, g, u, v, g.zeros(), 1e-3, RHO, (0.0, 0.0))
        assert abs(fx) < 1e-10 and abs(fy) < 1e-10 and abs(mz) < 1e-10


def test_control_volume_charges_the_fluids_momentum_change_to_the_body():
    """A uniform stream in the box speeding up by (0.2, -0.1) m/s in 0.1 s: the body inside must have pushed
    the fluid, F = -ρ A δu / Δt (A the box's area), with the moment of that about the box's centre zero."""
    from fish_sim.physics.viscous import control_volume as cv

    g = _field_grid()
    box = cv.box_around(g, (0.0, 0.0), 0.05, 2.0)
    area = (box.i1 - box.i0) * (box.j1 - box.j0) * g.dx**2
    centre = (g.origin[0] + ((box.i0 + box.i1) / 2 - 2) * g.dx, g.origin[1] + ((box.j0 + box.j1) / 2 - 2) * g.dx)
    one = g.zeros() + 1.0
    start = cv.Snapshot(g.zeros() + 1.0, g.zeros(), one, one)
    ld = cv.load(box, g, g.zeros() + 1.2, g.zeros() - 0.1, g.zeros(), one, one, start, 0.1, 1e-3, RHO, centre)
    assert ld.fx == pytest.approx(-RHO * area * 0.2 / 0.1, rel=1e-12)
    assert ld.fy == pytest.approx(RHO * area * 0.1 / 0.1, rel=1e-12)
    assert abs(ld.mz) < 1e-9 * abs(ld.fx) * 0.1
    # without a start the load is the surface's alone: nothing for a uniform stream
    assert cv.load(box, g, one, one, g.zeros(), one, one, None, 0.1, 1e-3, RHO, centre).fx == pytest.approx(0.0, abs=1e-12)


def test_bodies_too_close_for_their_control_volumes_are_refused():
    bodies = [Body(Circle(D / 2), Fixed((0.2, 0.2, 0.0)), name="a"), Body(Circle(D / 2), Fixed((0.31, 0.2, 0.0)), name="b")]
    with pytest.raises(ValueError, match="'a' and 'b' are too close"):
        ViscousFlow(Grid(64, 40, D / 10), Boundaries.channel(U), FluidParams(nu=1e-3, density=RHO), bodies=bodies)
