"""Field data of chapter 6: the reduced-velocity spring, the small free and forced runs, the cache."""

import math

import numpy as np
import pytest

from fish_sensing.flow import dataset as flow_dataset


def test_ellipse_added_moment_of_inertia_about_its_centre():
    from fish_sim.physics.panel import geometry

    a, b = 0.5, 0.2
    ell = geometry.ellipse(a, b, 200)
    i_body, i_added, total = flow_dataset.pin_inertia(ell, 2.0, 1.0, (0.0, 0.0))
    # body: rho pi a b (a^2 + b^2) / 4; added (potential flow): pi rho (a^2 - b^2)^2 / 8
    assert i_body == pytest.approx(2.0 * math.pi * a * b * (a * a + b * b) / 4, rel=1e-3)
    assert i_added == pytest.approx(math.pi * (a * a - b * b) ** 2 / 8, rel=2e-2)
    assert total == pytest.approx(i_body + i_added)
    # about an off-centre pin both grow (parallel axis, and the added mass of the translation)
    off = flow_dataset.pin_inertia(ell, 2.0, 1.0, (a, 0.0))
    assert off[0] > i_body and off[1] > i_added


def test_spring_gives_the_requested_reduced_velocity():
    from fish_sim import scenario as scenarios

    values = scenarios.get("obstacle").validate({})
    for u_star in (1.0, 7.0, 15.0):
        k, c, f_n = flow_dataset.free_spring(values, u_star, 0.2)
        assert values["U_inf"] / (f_n * values["chord"]) == pytest.approx(u_star)
        inertia = k / (2 * math.pi * f_n) ** 2
        assert c / (2 * math.sqrt(k * inertia)) == pytest.approx(0.2)
    assert flow_dataset.free_spring(values, 1.0, 0.2)[0] > flow_dataset.free_spring(values, 2.0, 0.2)[0]


@pytest.mark.parametrize("case", flow_dataset.CASES)
def test_small_runs_have_consistent_samples_and_are_cached_and_seeded(case, tmp_path):
    cfg = flow_dataset.config(case, small=True, cache_dir=str(tmp_path / case))
    cfg = flow_dataset.replace(
        cfg, n_snapshots=12, **({"u_star": (6.0,)} if case == "free" else {"amplitudes": (0.5,)})
    )
    (run,) = flow_dataset.generate(cfg, processes=1, progress=False)
    M, P = 12, cfg.grid.nx * cfg.grid.ny
    assert run.surface.shape == (M, 10) and run.pressure.shape == (M, P) and run.velocity.shape == (M, P, 2)
    assert np.all(np.isfinite(run.surface)) and run.dt == pytest.approx(1.0 / cfg.sample_rate)
    assert np.abs(run.surface - run.ambient).max() > 0  # the lateral line feels the flow
    outside = np.isfinite(run.pressure).all(axis=0)
    assert outside.mean() > 0.8
    # far from the bodies the velocity is near the free stream
    assert np.median(run.velocity[:, outside, 0]) == pytest.approx(run.U, rel=0.3)
    path = flow_dataset.run_path(cfg, cfg.params[0])
    stamp = path.stat().st_mtime_ns
    again = flow_dataset.generate(cfg, processes=1, progress=False)[0]
    assert path.stat().st_mtime_ns == stamp  # read from the cache, not simulated again
    np.testing.assert_array_equal(again.surface, run.surface)
    # same seed, fresh cache: the same data
    fresh = flow_dataset.generate(flow_dataset.replace(cfg, cache_dir=str(tmp_path / "again")), 1, False)[0]
    np.testing.assert_array_equal(fresh.surface, run.surface)
    np.testing.assert_array_equal(fresh.pressure, run.pressure)


def test_bad_configurations_are_refused():
    with pytest.raises(ValueError, match="u_star"):
        flow_dataset.FreeConfig(u_star=(0.0,))
    with pytest.raises(ValueError, match="whole number of steps"):
        flow_dataset.ForcedConfig(dt=0.3)
    with pytest.raises(ValueError, match="grid"):
        flow_dataset.Grid(0, -1, 0, 1, 4, 4)
    with pytest.raises(ValueError, match="case"):
        flow_dataset.config("nope")
