"""Viscous solver: each domain boundary condition against an exact solution or a physical property.

Coarse grids only (16 to 64 cells a side): the whole file runs in seconds on one thread.
"""

import math

import pytest
import torch

from fish_sim.physics.viscous import (
    Body,
    Boundaries,
    Circle,
    ConvectiveOutflow,
    Fixed,
    FluidParams,
    Grid,
    Inflow,
    Periodic,
    ViscousFlow,
    Wall,
)
from fish_sim.physics.viscous.grid import G


def rows(grid):
    return slice(G, grid.ny + G)


# ---- grid ---------------------------------------------------------------------------------------------
def test_grid_axes_place_cells_and_faces_on_the_staggered_lattice():
    g = Grid(16, 8, 0.5, origin=(1.0, -2.0), dtype=torch.float64)
    assert g.shape == (20, 12) and g.cells == 128 and g.width == 8.0 and g.height == 4.0
    xc, yc = g.axes("cell")
    xu, yu = g.axes("u")
    xv, yv = g.axes("v")
    # the first interior cell's centre is half a cell inside the lower-left corner
    assert xc[G].item() == pytest.approx(1.25) and yc[G].item() == pytest.approx(-1.75)
    # the left boundary face u[G] sits on x0, the bottom face v[:, G] on y0, the right/top at x0 + W, y0 + H
    assert xu[G].item() == pytest.approx(1.0) and xu[g.nx + G].item() == pytest.approx(9.0)
    assert yv[G].item() == pytest.approx(-2.0) and yv[g.ny + G].item() == pytest.approx(2.0)
    # u-faces lie at cell-centre heights and v-faces at cell-centre abscissae
    assert torch.equal(yu, yc) and torch.equal(xv, xc)
    assert g.interior(g.zeros()).shape == (16, 8)


# ---- periodic: Taylor-Green vortex ----------------------------------------------------------------------
def taylor_green_error(n, nu=0.1, duration=0.5):
    """Max error of u against u = sin x cos y exp(-2 nu t) in the 2 pi periodic box, and the flow."""
    g = Grid(n, n, 2 * math.pi / n, dtype=torch.float64)

    def initial(x, y):
        return torch.sin(x) * torch.cos(y), -torch.cos(x) * torch.sin(y)

    flow = ViscousFlow(g, Boundaries.periodic(), FluidParams(nu=nu, density=1.0, poisson_tol=1e-8), initial=initial)
    flow.advance(duration)
    assert flow.time == pytest.approx(duration, abs=1e-12)
    xu, yu = g.axes("u")
    X, Y = torch.meshgrid(xu, yu, indexing="ij")
    exact = torch.sin(X) * torch.cos(Y) * math.exp(-2.0 * nu * flow.time)
    return float((g.interior(flow.u) - g.interior(exact)).abs().max()), flow


def test_taylor_green_decays_like_the_exact_solution_and_the_error_falls_with_the_grid():
    e16, _ = taylor_green_error(16)
    e32, flow = taylor_green_error(32)
    decay = math.exp(-2 * 0.1 * 0.5)
    assert e32 < 0.01 * decay  # 1 % of the amplitude at 32 cells per wavelength
    assert e32 < e16 / 2.5  # at least first order, nearly second: halving dx divides the error by > 2.5
    # the kinetic energy decays like exp(-4 nu t) (cell-centred average of the exact field's energy = pi^2)
    uc, vc = flow.cell_velocity()
    energy = float((uc**2 + vc**2).sum()) * flow.grid.dx**2 / 2
    assert energy == pytest.approx(math.pi**2 * math.exp(-4 * 0.1 * flow.time), rel=0.02)
    # periodic ghosts are exact copies of the opposite side
    n = flow.grid.nx
    assert torch.equal(flow.u[:G], flow.u[n:n + G]) and torch.equal(flow.u[n + G:], flow.u[G:2 * G])
    assert torch.equal(flow.v[:, :G], flow.v[:, n:n + G]) and torch.equal(flow.v[:, n + G:], flow.v[:, G:2 * G])


def test_float32_runs_the_same_taylor_green_decay():
    """The same code in float32: the decay agrees with float64 to single precision's few digits."""
    out = []
    for dtype in (torch.float32, torch.float64):
        g = Grid(16, 16, 2 * math.pi / 16, dtype=dtype)

        def initial(x, y):
            return torch.sin(x) * torch.cos(y), -torch.cos(x) * torch.sin(y)

        flow = ViscousFlow(g, Boundaries.periodic(), FluidParams(nu=0.1, density=1.0), initial=initial)
        for _ in range(5):
            flow.step(dt=0.05)
        assert flow.u.dtype == dtype
        out.append(flow.u.double())
    assert float((out[0] - out[1]).abs().max()) < 1e-4


# ---- inflow -----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def noslip_uniform():
    """Uniform inflow into a no-slip channel 2 x 1 (32 x 16 cells), Re_H = 100, after 1 s."""
    torch.set_num_threads(1)
    g = Grid(32, 16, 1 / 16, dtype=torch.float64)
    flow = ViscousFlow(g, Boundaries.channel(1.0, "uniform", slip=False), FluidParams(nu=0.01, density=1.0))
    flow.advance(1.0)
    return flow


@pytest.fixture(scope="module")
def poiseuille():
    """Parabolic inflow into a no-slip channel 4 x 1: Poiseuille flow, an exact steady solution."""
    torch.set_num_threads(1)
    g = Grid(64, 16, 1 / 16, dtype=torch.float64)
    flow = ViscousFlow(g, Boundaries.channel(1.0, "parabolic", slip=False),
                       FluidParams(nu=0.02, density=1.0, poisson_tol=1e-6))
    flow.advance(0.5)
    return flow


def test_uniform_inflow_holds_its_speed_on_every_inlet_face(noslip_uniform):
    f = noslip_uniform
    assert torch.all(f.u[G, rows(f.grid)] == 1.0)
    # no flow across the inlet sideways: v vanishes on the inlet plane (odd mirror into the ghosts)
    assert torch.allclose(f.v[G - 1, G + 1:f.grid.ny + G], -f.v[G, G + 1:f.grid.ny + G], atol=1e-14)


def test_parabolic_inflow_takes_the_profile_at_the_face_centres(poiseuille):
    f, g = poiseuille, poiseuille.grid
    eta = (torch.arange(g.ny, dtype=torch.float64) + 0.5) / g.ny
    assert torch.allclose(f.u[G, rows(g)], 4.0 * eta * (1.0 - eta), atol=1e-12)
    # its flux is the parabola's 2/3 U H, to the midpoint rule's O(1/ny^2)
    q = float(f.u[G, rows(g)].sum()) * g.dx
    assert q == pytest.approx(2.0 / 3.0, rel=1.0 / g.ny**2)


def test_poiseuille_flow_is_kept_with_the_exact_pressure_gradient(poiseuille):
    f, g = poiseuille, poiseuille.grid
    # the profile half-way down the channel stays the inflow's parabola
    assert torch.allclose(f.u[G + 48, rows(g)], f.u[G, rows(g)], atol=0.01)
    assert float(g.interior(f.v).abs().max()) < 0.01
    # dp/dx = mu u'' = -8 rho nu U / H^2
    p = g.interior(f.p)
    dpdx = float(p[40].mean() - p[20].mean()) / (20 * g.dx)
    assert dpdx == pytest.approx(-8 * 0.02 * 1.0, rel=0.05)


# ---- convective outflow -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def slip_cylinder():
    """A cylinder in a slip-walled channel (64 x 32 cells, D = 8 cells), uniform inflow, Re_D = 100."""
    torch.set_num_threads(1)
    g = Grid(64, 32, 1 / 16, dtype=torch.float64)
    body = Body(Circle(0.25), Fixed((1.0, 1.0, 0.0)), name="cylinder")
    flow = ViscousFlow(g, Boundaries.channel(1.0, slip=True), FluidParams(nu=0.005, density=1.0), bodies=[body])
    for _ in range(25):
        flow.step()
    return flow


def test_convective_outflow_carries_out_what_flows_in(slip_cylinder):
    f, g = slip_cylinder, slip_cylinder.grid
    q_in = float(f.u[G, rows(g)].sum())
    q_out = float(f.u[g.nx + G, rows(g)].sum())
    assert q_out == pytest.approx(q_in, rel=1e-9)
    # and, the flow being divergence-free, every cross-section of the channel carries the same flux
    q = f.u[G:g.nx + G + 1, rows(g)].sum(dim=1)
    assert float((q - q_in).abs().max()) < 1e-3 * q_in
    # the exit is disturbed by the wake, but its mean speed is the inflow's
    assert float(f.u[g.nx + G, rows(g)].mean()) == pytest.approx(1.0, rel=1e-9)


def test_outflow_is_zero_gradient_for_the_tangential_velocity(slip_cylinder):
    f, g = slip_cylinder, slip_cylinder.grid
    last = g.nx + G - 1
    assert torch.equal(f.v[last + 1], f.v[last])
    assert torch.equal(f.u[g.nx + G + 1, rows(g)], f.u[g.nx + G, rows(g)])


def test_uniform_stream_in_a_slip_channel_is_an_exact_steady_solution():
    g = Grid(32, 16, 0.1, dtype=torch.float64)
    flow = ViscousFlow(g, Boundaries.channel(2.0, slip=True), FluidParams(nu=0.01, density=1.0))
    for _ in range(10):
        flow.step()
    assert torch.allclose(g.interior(flow.u), torch.full((32, 16), 2.0, dtype=torch.float64), atol=1e-12)
    assert float(g.interior(flow.v).abs().max()) < 1e-12


def test_inflow_outflow_with_periodic_sides_keeps_a_uniform_stream():
    g = Grid(32, 16, 0.1, dtype=torch.float64)
    bcs = Boundaries(Inflow(1.5), ConvectiveOutflow(), Periodic(), Periodic())
    flow = ViscousFlow(g, bcs, FluidParams(nu=0.01, density=1.0))
    for _ in range(5):
        flow.step()
    assert torch.allclose(g.interior(flow.u), torch.full((32, 16), 1.5, dtype=torch.float64), atol=1e-12)


# ---- walls ----------------------------------------------------------------------------------------
def test_slip_walls_have_no_normal_flow_and_no_shear(slip_cylinder):
    f, g = slip_cylinder, slip_cylinder.grid
    ny = g.ny
    assert torch.all(f.v[:, G] == 0.0) and torch.all(f.v[:, ny + G] == 0.0)
    # the cylinder bends the stream, so the tangential velocity varies along the wall ...
    assert float(f.u[G:g.nx + G, G].std()) > 1e-3
    # ... but its wall-normal gradient is zero: the ghosts mirror the first interior rows
    assert torch.equal(f.u[:, G - 1], f.u[:, G]) and torch.equal(f.u[:, G - 2], f.u[:, G + 1])
    assert torch.equal(f.u[:, ny + G], f.u[:, ny + G - 1]) and torch.equal(f.u[:, ny + G + 1], f.u[:, ny + G - 2])
    # and the normal component is odd across the wall
    assert torch.equal(f.v[:, G - 1], -f.v[:, G + 1])


def test_no_slip_walls_hold_the_fluid_at_rest_on_the_wall(noslip_uniform):
    f, g = noslip_uniform, noslip_uniform.grid
    ny = g.ny
    # ghost antisymmetry: the tangential velocity interpolated onto the wall is zero
    assert torch.equal(f.u[:, G - 1], -f.u[:, G]) and torch.equal(f.u[:, G - 2], -f.u[:, G + 1])
    assert torch.equal(f.u[:, ny + G], -f.u[:, ny + G - 1])
    assert torch.all(f.v[:, G] == 0.0) and torch.all(f.v[:, ny + G] == 0.0)
    # a boundary layer has grown: slow next to the walls, faster than the inflow on the centreline
    profile = f.u[G + 24, rows(g)]
    assert float(profile[0]) < 0.5 * float(profile.max())
    assert float(profile[-1]) < 0.5 * float(profile.max())
    assert float(profile[ny // 2]) > 1.05
    assert torch.allclose(profile, profile.flip(0), atol=1e-9)  # symmetric about the centreline


def test_walls_all_round_keep_a_closed_box_at_rest_and_divergence_free():
    """A swirl in a closed no-slip box: the walls let nothing through, and the swirl only decays."""
    g = Grid(16, 16, 1 / 16, dtype=torch.float64)

    def initial(x, y):
        return (torch.sin(math.pi * x) ** 2 * torch.sin(2 * math.pi * y),
                -torch.sin(2 * math.pi * x) * torch.sin(math.pi * y) ** 2)

    bcs = Boundaries(Wall(slip=False), Wall(slip=False), Wall(slip=False), Wall(slip=False))
    flow = ViscousFlow(g, bcs, FluidParams(nu=0.01, density=1.0), initial=initial)
    uc, vc = flow.cell_velocity()
    e0 = float((uc**2 + vc**2).sum())
    for _ in range(10):
        flow.step()
    uc, vc = flow.cell_velocity()
    assert float((uc**2 + vc**2).sum()) < e0
    assert torch.all(flow.u[G] == 0.0) and torch.all(flow.u[g.nx + G] == 0.0)
    assert float(flow.divergence().abs().max()) * g.dx <= flow.fluid.poisson_tol * 1.0001
