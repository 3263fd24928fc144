"""Bad input to the viscous solver raises ValueError naming the field; a run that blows up raises
SimulationDiverged saying what and when."""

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
    SimulationDiverged,
    TransverseSpring,
    ViscousFlow,
    Wall,
)
from fish_sim.physics.viscous.grid import G


def box(n=16, dx=0.1, **kw):
    return Grid(n, n, dx, dtype=torch.float64, **kw)


# ---- FluidParams ------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, field", [
    ({"nu": 0.0}, "nu"), ({"nu": -1e-3}, "nu"), ({"nu": float("nan")}, "nu"), ({"nu": float("inf")}, "nu"),
    ({"density": 0.0}, "density"), ({"density": float("nan")}, "density"),
    ({"cfl": 0.0}, "cfl"), ({"cfl": 1.5}, "cfl"),
    ({"eps": 0.1}, "eps"), ({"eps": 5.0}, "eps"),
    ({"poisson_tol": 0.0}, "poisson_tol"), ({"poisson_tol": 1.0}, "poisson_tol"),
    ({"max_cycles": 0}, "max_cycles"), ({"max_cycles": 2.5}, "max_cycles"),
    ({"smoother": "sor"}, "smoother"),
    ({"sub_iterations": 0}, "sub_iterations"), ({"sub_iterations": 50}, "sub_iterations"),
    ({"reference_speed": 0.0}, "reference_speed"), ({"reference_speed": -1.0}, "reference_speed"),
    ({"max_dt": 0.0}, "max_dt"), ({"max_dt": float("nan")}, "max_dt"),
])
def test_bad_fluid_params_name_the_field(kw, field):
    args = {"nu": 1e-3} | kw
    with pytest.raises(ValueError, match=rf"fluid\.{field}\b"):
        FluidParams(**args)


def test_good_fluid_params_pass():
    f = FluidParams(nu=1e-6, density=1.0, cfl=1.0, eps=2.0, smoother="jacobi", sub_iterations=3, max_dt=0.1)
    assert f.nu == 1e-6 and f.sub_iterations == 3


# ---- Grid ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, field", [
    ({"nx": 7}, "grid.nx"), ({"ny": 16.0}, "grid.ny"), ({"nx": True}, "grid.nx"),
    ({"dx": 0.0}, "grid.dx"), ({"dx": float("inf")}, "grid.dx"),
    ({"origin": (0.0, float("nan"))}, "grid.origin"),
    ({"dtype": torch.int32}, "grid.dtype"), ({"device": "tpu"}, "grid.device"),
])
def test_bad_grids_name_the_field(kw, field):
    args = {"nx": 16, "ny": 16, "dx": 0.1} | kw
    with pytest.raises(ValueError, match=field):
        Grid(**args)


@pytest.mark.parametrize("nx, ny", [(30, 30), (16, 30), (18, 36)])
def test_a_grid_the_multigrid_cannot_coarsen_is_refused_naming_it(nx, ny):
    with pytest.raises(ValueError, match=f"grid {nx} x {ny}"):
        ViscousFlow(Grid(nx, ny, 0.1), Boundaries(), FluidParams(nu=1e-3))


# ---- Boundaries ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, field", [
    ({"left": Periodic()}, "boundaries.left and boundaries.right"),
    ({"right": Periodic()}, "boundaries.left and boundaries.right"),
    ({"top": Periodic()}, "boundaries.bottom and boundaries.top"),
    ({"right": Inflow(1.0)}, "boundaries.right"),
    ({"bottom": Inflow(1.0)}, "boundaries.bottom"),
    ({"left": ConvectiveOutflow(1.0)}, "boundaries.left"),
    ({"top": ConvectiveOutflow(1.0)}, "boundaries.top"),
    ({"right": ConvectiveOutflow()}, "boundaries.right"),  # no speed and no inflow to take it from
    ({"bottom": "wall"}, "boundaries.bottom"),
])
def test_bad_boundary_combinations_name_the_side(kw, field):
    with pytest.raises(ValueError, match=field):
        Boundaries(**kw)


def test_bad_inflows_name_the_field():
    with pytest.raises(ValueError, match="inflow.profile"):
        Inflow(1.0, "cubic")
    with pytest.raises(ValueError, match="inflow.speed"):
        Inflow(float("nan"))


def test_good_boundary_combinations_pass():
    assert Boundaries(Inflow(1.0), ConvectiveOutflow(), Periodic(), Periodic()).periodic_y
    assert Boundaries(Wall(), ConvectiveOutflow(0.5), Wall(False), Wall()).has_outflow
    assert Boundaries.channel(1.0, "parabolic", slip=False).reference_speed() == 1.0


# ---- the flow's own arguments ------------------------------------------------------------------------
def test_wrong_argument_types_are_refused():
    g, b, f = box(), Boundaries(), FluidParams(nu=1e-3)
    with pytest.raises(ValueError, match="grid"):
        ViscousFlow("grid", b, f)
    with pytest.raises(ValueError, match="boundaries"):
        ViscousFlow(g, "walls", f)
    with pytest.raises(ValueError, match="fluid"):
        ViscousFlow(g, b, 1e-3)
    with pytest.raises(ValueError, match="bodies"):
        ViscousFlow(g, b, f, bodies=[Circle(0.1)])
    with pytest.raises(ValueError, match="initial"):
        ViscousFlow(g, b, f, initial=(float("nan"), 0.0))


@pytest.mark.parametrize("pose", [(2.0, 0.8, 0.0), (0.8, -0.5, 0.0), (0.05, 0.8, 0.0), (0.8, 1.5, 0.0)])
def test_a_body_outside_the_domain_is_refused_naming_it(pose):
    # the domain is 1.6 m square; a circle of radius 0.1 must keep its centre 0.1 + 2 cells from every side
    body = Body(Circle(0.1), Fixed(pose), name="obstacle")
    with pytest.raises(ValueError, match=r"body 'obstacle' .* outside the domain"):
        ViscousFlow(box(), Boundaries(), FluidParams(nu=1e-3), bodies=[body])


def test_a_body_just_inside_the_domain_is_accepted():
    body = Body(Circle(0.1), Fixed((0.31, 1.29, 0.0)), name="obstacle")
    flow = ViscousFlow(box(), Boundaries(), FluidParams(nu=1e-3), bodies=[body])
    assert flow.bodies[0].footprint is not None


# ---- the time step -------------------------------------------------------------------------------------
@pytest.fixture()
def stream():
    return ViscousFlow(box(32), Boundaries.channel(1.0), FluidParams(nu=1e-3, density=1.0))


@pytest.mark.parametrize("dt", [1e3, 0.2, -0.01, 0.0, float("nan"), float("inf")])
def test_an_unstable_or_meaningless_dt_is_refused(stream, dt):
    with pytest.raises(ValueError, match=r"\bdt\b"):
        stream.step(dt=dt)
    assert stream.steps == 0 and stream.time == 0.0  # nothing was advanced


def test_a_dt_up_to_cfl_one_is_accepted(stream):
    limit = stream.stable_dt() / stream.fluid.cfl  # the CFL = 1 step: 0.1 m at about 1 m/s
    assert limit == pytest.approx(0.1 / (1.0 + 5 * 1e-3 / 0.1), rel=1e-6)
    assert stream.step(dt=0.99 * limit) == pytest.approx(0.99 * limit)
    assert stream.steps == 1


# ---- divergence ----------------------------------------------------------------------------------------
def test_a_nan_in_the_velocity_raises_simulation_diverged_saying_when():
    flow = ViscousFlow(box(), Boundaries.periodic(), FluidParams(nu=1e-2, density=1.0), initial=(1.0, 0.5))
    flow.step()
    flow.u[G + 3, G + 4] = float("nan")
    with pytest.raises(SimulationDiverged, match=r"t = [0-9.e-]+ s \(step 1\)"):
        flow.step()


def test_a_poisson_solve_that_cannot_converge_raises_simulation_diverged():
    def initial(x, y):
        return torch.sin(2 * math.pi * x / 1.6) * torch.cos(2 * math.pi * y / 1.6), 0.0 * x

    fluid = FluidParams(nu=1e-2, density=1.0, poisson_tol=1e-9, max_cycles=1)
    flow = ViscousFlow(box(), Boundaries.periodic(), fluid, initial=initial)
    with pytest.raises(SimulationDiverged, match=r"(?i)poisson.*t = 0 s \(step 0\).*1 V-cycle"):
        flow.step()


def test_a_flow_far_beyond_its_reference_speed_is_a_blow_up():
    """A field 10^4 times the reference speed is what a blow-up looks like: the check says so."""
    fluid = FluidParams(nu=1e-2, density=1.0, reference_speed=1e-4)
    flow = ViscousFlow(box(), Boundaries.periodic(), fluid, initial=(1.0, 0.0))
    with pytest.raises(SimulationDiverged, match=r"blew up at t = .* \(step 1\)"):
        flow.step()


def test_a_body_whose_state_goes_non_finite_raises_simulation_diverged():
    """Bug: solver.py's _check has a 'body reached a non-finite state' SimulationDiverged, but a NaN pose
    never gets there: body.measure's input check raises ValueError ('outside the domain') first."""
    m = 1000 * math.pi * 0.1**2 / 4
    motion = TransverseSpring(m, 10.0, 0.0, pose=(0.8, 0.8, 0.0), added_mass=m)
    body = Body(Circle(0.05), motion, name="cylinder")
    flow = ViscousFlow(box(), Boundaries(), FluidParams(nu=1e-3), bodies=[body])
    flow.step()
    motion.qd = float("nan")  # what a blown-up body equation leaves behind
    with pytest.raises(SimulationDiverged, match="cylinder"):
        flow.step()


def test_a_poisson_solve_short_of_its_tolerance_is_not_passed_silently():
    """solver.py's docstring: a Poisson solve that does not converge raises SimulationDiverged.  _project lets
    any residual up to 50 x the tolerance through, so a step can return with the divergence 10 x over its
    bound and nothing but stats.converged = False to say so."""
    def initial(x, y):
        return torch.sin(2 * math.pi * x / 1.6) * torch.cos(2 * math.pi * y / 1.6), 0.0 * x

    fluid = FluidParams(nu=1e-2, density=1.0, poisson_tol=2.5e-3, max_cycles=1)
    flow = ViscousFlow(box(), Boundaries.periodic(), fluid, initial=initial)
    try:
        flow.step()
    except SimulationDiverged:
        return
    assert all(s.converged for s in flow.stats.poisson), flow.stats.poisson
    assert float(flow.divergence().abs().max()) * flow.grid.dx <= fluid.poisson_tol * 1.0001
