"""The torch.compile fast path of the viscous solver gives the eager reference's step."""

import torch

from fish_sim.physics.viscous import Body, Boundaries, Circle, FluidParams, Grid, TransverseSpring, ViscousFlow


def _flow(compiled: bool) -> ViscousFlow:
    grid = Grid(64, 32, 1.0 / 8, origin=(-2.0, -2.0), dtype=torch.float64)
    spring = TransverseSpring.reduced(2.0, 0.1, 5.0, 1.0, 1.0, density=1.0)
    return ViscousFlow(grid, Boundaries.channel(1.0), FluidParams(nu=0.01, density=1.0, compile=compiled),
                       [Body(Circle(0.5), spring, "cylinder")],
                       initial=lambda x, y: (torch.ones_like(x), 0.2 * torch.exp(-((x - 1.0) ** 2 + y**2))))


def test_compiled_kernels_step_as_the_eager_reference():
    torch.set_num_threads(1)
    eager, fast = _flow(False), _flow(True)
    for _ in range(3):
        dt = eager.step()
        assert fast.step(dt) == dt
    for a, b in ((eager.u, fast.u), (eager.v, fast.v), (eager.p, fast.p)):
        assert torch.allclose(a, b, rtol=1e-9, atol=1e-9 * float(a.abs().max()))
    assert abs(eager.bodies[0].kin.pose[1] - fast.bodies[0].kin.pose[1]) < 1e-12
    assert eager.bodies[0].kin.pose[1] != 0.0  # the body moved: the coupled path ran
