"""Dataset generation, the St labels and the time split of §4.3, on the synthetic scenario."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_wake_synthetic import LEVER, register, signal

from fish_sensing.wake import cases as wake_cases
from fish_sensing.wake import dataset as wake_dataset
from fish_sensing.wake.dataset import CaseData, DatasetConfig, small_config


@pytest.fixture(scope="module")
def scenario():
    return register()


def test_strouhal_follows_eq_4_3():
    L = 0.05
    st = wake_dataset.strouhal(2.0, 0.1, 30.0, L)
    assert st == pytest.approx(2.0 * 0.5 * L * math.sin(math.radians(30.0)) / 0.1)
    assert wake_dataset.strouhal(1.0, 0.1, 30.0, L) == pytest.approx(2.0 * st)  # f doubles
    assert wake_dataset.strouhal(2.0, 0.2, 30.0, L) == pytest.approx(0.5 * st)  # u_inf doubles
    with pytest.raises(ValueError, match="positive"):
        wake_dataset.strouhal(0.0, 0.1, 30.0)


def test_strouhal_labels_one_per_combination_sorted():
    cfg = DatasetConfig()
    combos, values = wake_dataset.strouhal_classes(cfg)
    assert len(combos) == 27 == len(set(combos))
    assert list(values) == sorted(values)
    # T u_inf = 0.2 for (T 2.0, u 0.10) and (T 2.5, u 0.08): same St, two labels.
    a = values[combos.index((30.0, 2.0, 0.10))]
    b = values[combos.index((30.0, 2.5, 0.08))]
    assert a == pytest.approx(b)


def test_grid_has_every_combination_with_distinct_stable_seeds():
    cfg = DatasetConfig()
    runs = cfg.runs()
    assert len(runs) == 3 * 3 * 3 * 2 * 4 == 216
    assert len({r.key for r in runs}) == 216 and len({r.seed for r in runs}) == 216
    # A run's seed depends on the configuration seed and the run, not on the rest of the grid.
    sub = DatasetConfig(distances=(0.30,), body_cases=("tail",))
    full = {r.key: r.seed for r in runs}
    assert all(full[r.key] == r.seed for r in sub.runs())
    assert {r.key: r.seed for r in DatasetConfig(seed=1).runs()} != full


def test_config_refuses_bad_values():
    with pytest.raises(ValueError, match="body case"):
        DatasetConfig(body_cases=("sideways",))
    with pytest.raises(ValueError, match="periods"):
        DatasetConfig(periods=())
    with pytest.raises(ValueError, match="duration"):
        DatasetConfig(duration=10.0)


def test_split_is_in_time_order_70_20_10():
    b = wake_dataset.split_bounds(1000)
    assert b == {"train": (0, 700), "test": (700, 900), "validation": (900, 1000)}
    with pytest.raises(ValueError, match="sum"):
        wake_dataset.split_bounds(100, (0.5, 0.2, 0.1))


def test_simulated_run_is_sampled_at_30_hz_after_the_transient(scenario):
    cfg = small_config(scenario, scenario_values=(("noise", 0.0), ("jitter", 0.0)), duration=50.0, transient=3.0)
    spec = cfg.runs()[-1]
    run = wake_dataset.simulate_run(spec, cfg)
    assert run.channels == ("head", "tail")
    assert run.rates.shape == (1500, 2)
    assert np.allclose(np.diff(run.t), 1.0 / 30.0) and run.t[0] == pytest.approx(3.0)
    # Noise-free and without phase walk, the samples are the model's signal at the sample times.
    expected = np.array([signal(t, spec.A_deg, spec.T, spec.u_inf, "pinned") for t in run.t])
    np.testing.assert_allclose(run.rates, expected, atol=1e-9)


def test_sampling_interpolates_when_the_step_does_not_divide_the_period(scenario, monkeypatch):
    import test_wake_synthetic as syn

    monkeypatch.setattr(syn, "DT", 1.0 / 47.0)
    cfg = small_config(scenario, scenario_values=(("noise", 0.0), ("jitter", 0.0)), duration=50.0)
    spec = cfg.runs()[0]
    run = wake_dataset.simulate_run(spec, cfg)
    expected = np.array([signal(t, spec.A_deg, spec.T, spec.u_inf, "pinned") for t in run.t])
    # linear interpolation between steps of 1/47 s: error bounded by h^2/8 max|f''|
    bound = (1.0 / 47.0) ** 2 / 8.0 * np.abs(expected).max() * (2 * math.pi / spec.T * 3) ** 2
    assert np.abs(run.rates - expected).max() <= bound
    assert np.abs(run.rates - expected).max() > 1e-9  # it really interpolated


def test_generate_caches_is_seeded_and_parallel_equals_serial(scenario, tmp_path, monkeypatch):
    cfg = small_config(scenario, duration=50.0)
    a = wake_dataset.generate(cfg, tmp_path / "a", processes=2, progress=False)
    b = wake_dataset.generate(cfg, tmp_path / "b", processes=1, progress=False)
    assert len(a.runs) == 8
    for ra, rb in zip(a.runs, b.runs):
        assert ra.spec == rb.spec
        np.testing.assert_array_equal(ra.rates, rb.rates)
    # A second call reads the cache and simulates nothing.
    monkeypatch.setattr(wake_dataset, "simulate_run", lambda *a: (_ for _ in ()).throw(AssertionError("simulated")))
    c = wake_dataset.generate(cfg, tmp_path / "a", processes=2, progress=False)
    np.testing.assert_array_equal(c.runs[3].rates, a.runs[3].rates)
    # each run keeps its count of Kutta solves without a real root, read back from the cache too
    assert [r.kutta_vertex for r in c.runs] == [r.kutta_vertex for r in a.runs] == [r.kutta_vertex for r in b.runs]
    assert all(type(r.kutta_vertex) is int for r in c.runs)
    monkeypatch.undo()
    d = wake_dataset.generate(small_config(scenario, duration=50.0, seed=5), tmp_path / "a", progress=False)
    assert not np.array_equal(d.runs[0].rates, a.runs[0].rates)


def test_windows_stay_inside_their_part(scenario, tmp_path):
    cfg = small_config(scenario, duration=60.0)
    ds = wake_dataset.generate(cfg, tmp_path, processes=1, progress=False)
    # Replace each run's series by its sample index so a window tells where it came from.
    for r in ds.runs:
        r.rates[:] = np.arange(len(r.rates))[:, None]
    data = CaseData(ds, wake_cases.get("head_and_tail"))
    rng = np.random.default_rng(0)
    n = len(ds.runs[0].rates)
    bounds = wake_dataset.split_bounds(n)
    for part in wake_dataset.PARTS:
        w = data.draw(part, 200, rng)
        assert w.x.shape == (200 * 8, 2, 150)
        lo, hi = bounds[part]
        assert w.x.min() >= lo and w.x.max() <= hi - 1
        assert np.all(np.diff(w.x[:, 0], axis=1) == 1)  # contiguous samples
        # overlapping random starts, not a fixed tiling
        assert len(np.unique(w.x[:, 0, 0])) > 20
    # labels follow the run
    w = data.draw("train", 1, rng)
    for i, spec in enumerate(data.specs):
        assert tuple(w.labels[w.run == i][0]) == ds.labels(spec)


def test_case_data_needs_its_body_case(scenario, tmp_path):
    ds = wake_dataset.generate(small_config(scenario, duration=50.0), tmp_path, processes=1, progress=False)
    with pytest.raises(ValueError, match="fixed"):
        CaseData(ds, wake_cases.get("fixed"))


def test_a_diverged_run_is_reported_recorded_and_retried_on_request(scenario, tmp_path, monkeypatch):
    cfg = small_config(scenario, duration=50.0)
    real = wake_dataset.simulate_run
    bad = cfg.runs()[2].key

    def flaky(spec, config):
        if spec.key == bad:
            raise FloatingPointError("diverged at t=3 s")
        return real(spec, config)

    monkeypatch.setattr(wake_dataset, "simulate_run", flaky)
    ds = wake_dataset.generate(cfg, tmp_path, processes=1, progress=False)
    assert list(ds.failed) == [bad] and "diverged" in ds.failed[bad]
    assert len(ds.runs) == 7 and bad not in {r.spec.key for r in ds.runs}
    monkeypatch.undo()
    # the failure is remembered: a later call does not simulate the run again ...
    again = wake_dataset.generate(cfg, tmp_path, processes=1, progress=False)
    assert list(again.failed) == [bad] and len(again.runs) == 7
    # ... unless asked to, and then the (now healthy) run is simulated and cached
    again = wake_dataset.generate(cfg, tmp_path, processes=1, progress=False, retry_failed=True)
    assert not again.failed and len(again.runs) == 8


def test_st_labels_use_the_lever_the_scenario_reports(scenario, tmp_path):
    cfg = small_config(scenario, duration=50.0)
    ds = wake_dataset.generate(cfg, tmp_path, processes=1, progress=False)
    assert ds.lever_arm == LEVER != cfg.lever_arm
    for (a, t, u), st in zip(ds.strouhal_combos, ds.strouhal_values):
        assert st == pytest.approx(wake_dataset.strouhal(t, u, a, LEVER))
    assert ds.label_values["St"] == ds.strouhal_values


def test_each_run_is_simulated_with_one_blas_thread(scenario, tmp_path, monkeypatch):
    threadpoolctl = pytest.importorskip("threadpoolctl")
    seen, real = [], wake_dataset.simulate_run

    def spy(*args):
        seen.append(max(i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"))
        return real(*args)

    monkeypatch.setattr(wake_dataset, "simulate_run", spy)
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        wake_dataset.generate(small_config(scenario, duration=50.0), tmp_path, processes=1, progress=False)
        after = max(i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas")
    assert seen and set(seen) == {1}
    assert after == 2  # the limit is scoped to the simulation, not left on the caller
