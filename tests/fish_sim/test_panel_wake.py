"""Far-wake merging: bounded blob count, exact circulation, first moment of one-signed pairs."""

import numpy as np
import pytest

from fish_sim.physics.panel.flow import FlowBody, FlowParams, Kinematics, PanelFlow
from fish_sim.physics.panel.geometry import naca4
from fish_sim.physics.panel.threads import single_blas_thread


@pytest.fixture(autouse=True)
def _one_blas_thread():
    with single_blas_thread():
        yield


def _flow_with_wake(gammas, positions, cap):
    f = PanelFlow([FlowBody(naca4("0012", 1.0, 20))], FlowParams(max_vortices=cap, merge_distance=2.0))
    f.solve([Kinematics([0, 0, 0], [0, 0, 0])], shed=False)
    for k, (g, p) in enumerate(zip(gammas, positions)):
        f.wake.append(p, g, 0, k, 0.02)
    return f


def test_merging_bounds_the_count_and_conserves_circulation_and_moment():
    rng = np.random.default_rng(11)
    n = 60
    pos = np.column_stack([np.linspace(30.0, 0.8, n), rng.normal(scale=0.3, size=n)])
    gam = np.abs(rng.normal(size=n)) * 0.1  # one sign: the first moment is kept too
    near = np.hypot(*pos.T) < 2.0
    assert near.sum() >= 3
    f = _flow_with_wake(gam, pos, cap=25)
    f._merge()
    w = f.wake
    assert len(w) == 25
    assert w.gammas.sum() == pytest.approx(gam.sum(), abs=1e-14)
    np.testing.assert_allclose((w.gammas[:, None] * w.positions).sum(axis=0), (gam[:, None] * pos).sum(axis=0),
                               atol=1e-12)
    # blobs near the body (within merge_distance) are left alone; blobs stay in order of birth
    np.testing.assert_array_equal(w.positions[-near.sum():], pos[near])
    assert np.all(np.diff(w.birth) > 0)


def test_merging_mixed_signs_keeps_total_circulation_exactly():
    rng = np.random.default_rng(12)
    n = 40
    pos = np.column_stack([np.linspace(3.0, 20.0, n), rng.normal(scale=0.5, size=n)])
    gam = rng.normal(size=n) * 0.1
    f = _flow_with_wake(gam, pos, cap=10)
    f._merge()
    assert len(f.wake) == 10
    assert f.wake.gammas.sum() == pytest.approx(gam.sum(), abs=1e-13)


def test_merged_core_keeps_the_second_moment_of_vorticity():
    pos = np.array([[5.0, 0.0], [5.3, 0.4], [40.0, 0.0]])
    gam = np.array([0.2, 0.1, -0.1])
    f = _flow_with_wake(gam, pos, cap=2)
    f._merge()
    w = f.wake
    c = (gam[:2, None] * pos[:2]).sum(axis=0) / gam[:2].sum()
    second = (gam[:2] * (0.02**2 + ((pos[:2] - c) ** 2).sum(axis=1))).sum() / gam[:2].sum()
    assert w.cores[0] ** 2 == pytest.approx(second)
    np.testing.assert_allclose(w.positions[0], c)
    assert w.cores[1] == 0.02


def test_core_spreading_grows_cores_as_lamb_oseen_and_keeps_circulation():
    # Two far blobs beside a body at rest: with viscosity nu each core grows as delta^2 = delta_0^2 + 4 nu t.
    nu, dt, steps = 0.01, 0.05, 20
    f = PanelFlow([FlowBody(naca4("0012", 1.0, 20))], FlowParams(max_vortices=50, merge_distance=2.0, viscosity=nu))
    kin = [Kinematics([0, 0, 0], [0, 0, 0])]
    f.solve(kin, shed=False)
    f.wake.append(np.array([20.0, 0.0]), 0.3, 0, 0, 0.02)
    f.wake.append(np.array([20.0, 3.0]), -0.1, 0, 1, 0.05)
    for _ in range(steps):
        f.advect(dt, kin)
    np.testing.assert_allclose(f.wake.cores, np.sqrt(np.array([0.02, 0.05]) ** 2 + 4 * nu * dt * steps), rtol=1e-12)
    assert f.wake.gammas.sum() == pytest.approx(0.2, abs=1e-15)
    # inviscid: cores stay as shed
    g = PanelFlow([FlowBody(naca4("0012", 1.0, 20))], FlowParams(max_vortices=50, merge_distance=2.0))
    g.solve(kin, shed=False)
    g.wake.append(np.array([20.0, 0.0]), 0.3, 0, 0, 0.02)
    g.advect(dt, kin)
    assert g.wake.cores[0] == 0.02
    with pytest.raises(ValueError, match="viscosity"):
        FlowParams(viscosity=-1.0)
