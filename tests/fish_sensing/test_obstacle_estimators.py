"""fish_sensing.koopman.estimators, trained on tiny data of the SYNTHETIC stand-in scenario."""

import json
from dataclasses import replace

import numpy as np
import pytest
import torch
from test_obstacle_synthetic import register_synthetic

from fish_sensing import dmd
from fish_sensing.koopman import dataset as od
from fish_sensing.koopman import estimators as oe

TINY = oe.TrainConfig(runs=2, n_train=600, n_val=100, min_epochs=5, max_epochs=25, seed=3)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    torch.set_num_threads(1)
    config = od.DatasetConfig(
        scenario=register_synthetic(),
        grid=3,
        n_val=3,
        n_test=4,
        duration=25.0,
        cache_dir=str(tmp_path_factory.mktemp("obstacle")),
    )
    return od.generate(config, processes=2, show_progress=False)


@pytest.mark.parametrize(
    "kind, shape, width",
    [
        ("time_cnn", (10, 150), 168),  # 12 filters x 14 samples (§5.4.1)
        ("direct_mode", (36,), 36),  # Z of eq. 5.28
        ("mode_kernel", (108,), 108),  # 3 modes x 36 training runs (§5.4.3)
        ("spectral_image", (1, 10, 10), 108),  # 12 filters x 3 x 3 (§5.4.4)
    ],
)
def test_feature_extractors_have_the_dissertations_widths(kind, shape, width):
    net = oe.EstimatorNet(kind, n_sensors=10, length=150, library_size=36)
    assert net.feature_width == width
    assert tuple(net.in_mean.shape) == shape
    linear = [m for m in net.head if isinstance(m, torch.nn.Linear)]
    assert [m.out_features for m in linear] == [200, 100, 100, 50, 50, 2]
    assert sum(isinstance(m, torch.nn.ReLU) for m in net.head) == 5
    assert net(torch.zeros((3, *shape))).shape == (3, 2)


def test_window_features_match_the_dmd_module(data):
    w = od.Sampler().sample(data.train, 2, np.random.default_rng(0)).pressure
    np.testing.assert_allclose(oe.window_features("direct_mode", w[0]), dmd.surface_features(w[0]))
    lib = oe.mode_library(data.train, od.Sampler())
    assert lib.shape == (9, 10, 3)
    beta = oe.window_features("mode_kernel", w[1], lib)
    assert beta.shape == (27,) and np.all((beta >= 0) & (beta <= 1 + 1e-9))
    img = oe.window_features("spectral_image", w[0])
    assert img.shape == (1, 10, 10)
    with pytest.raises(ValueError, match="library"):
        oe.window_features("mode_kernel", w[0])
    with pytest.raises(ValueError, match="kind must be one of"):
        oe.window_features("lstm", w[0])


def test_direct_mode_estimator_learns_the_obstacle_position(data):
    res = oe.train("direct_mode", data, TINY)
    test = oe.testing_windows(data, count=200)
    baseline = oe.baseline_mse(data, test)
    score = oe.mse(res.estimator.predict(test.pressure), test.targets)
    assert score < 0.2 * baseline, (score, baseline)
    # The best of the runs is kept (eqs. 5.34-5.35) and it scores its recorded validation loss.
    assert len(res.min_val_loss) == 2 and res.best_run == int(np.argmin(res.min_val_loss))
    rng = np.random.default_rng([TINY.seed, res.best_run])
    od.Sampler().sample(data.train, TINY.n_train, rng)
    val = od.Sampler().sample(data.val, TINY.n_val, rng)
    val_loss = oe.mse(res.estimator.predict(val.pressure), val.targets)
    assert val_loss == pytest.approx(min(res.min_val_loss), rel=1e-4)


def test_early_stopping_of_section_5_4_5(data):
    config = replace(TINY, runs=1, min_epochs=3, max_epochs=200, stop_factor=1.02, lr=0.03)
    res = oe.train("direct_mode", data, config)
    curve = np.array(res.curves[0])
    assert 3 <= len(curve) < 200
    # It stopped at the first epoch past min_epochs whose loss exceeded 1.02 x the minimum so far.
    running_min = np.minimum.accumulate(curve)
    exceeded = [e for e in range(3, len(curve) + 1) if curve[e - 1] > 1.02 * running_min[e - 2]]
    assert exceeded and exceeded[0] == len(curve)
    assert res.min_val_loss[0] == pytest.approx(curve.min())


def test_training_is_seeded(data):
    config = replace(TINY, runs=1, max_epochs=3, min_epochs=3)
    a = oe.train("time_cnn", data, config).estimator.net.state_dict()
    b = oe.train("time_cnn", data, config).estimator.net.state_dict()
    c = oe.train("time_cnn", data, replace(config, seed=4)).estimator.net.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_training_runs_in_worker_processes_give_the_same_estimator(data):
    config = replace(TINY, runs=2, max_epochs=3, min_epochs=3)
    one = oe.train("direct_mode", data, config)
    two = oe.train("direct_mode", data, config, processes=2)
    a, b = one.estimator.net.state_dict(), two.estimator.net.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert one.min_val_loss == two.min_val_loss and one.best_run == two.best_run and one.curves == two.curves
    with pytest.raises(ValueError, match="processes"):
        oe.train("direct_mode", data, config, processes=0)


@pytest.mark.parametrize("kind", ["mode_kernel", "spectral_image"])
def test_save_and_load_give_the_same_predictions(data, kind, tmp_path):
    res = oe.train(kind, data, replace(TINY, runs=1, max_epochs=2, min_epochs=2))
    path = tmp_path / "est.pt"
    res.estimator.meta = {"note": "tiny"}
    res.estimator.save(path)
    back = oe.ObstacleEstimator.load(path)
    assert back.kind == kind and back.meta == {"note": "tiny"}
    w = oe.testing_windows(data, count=20).pressure
    np.testing.assert_array_equal(back.predict(w), res.estimator.predict(w))
    with pytest.raises(ValueError, match="window must have shape"):
        back.predict(w[:, :, :100])
    with pytest.raises(FileNotFoundError):
        oe.ObstacleEstimator.load(tmp_path / "missing.pt")


def test_bad_training_configuration_is_refused(data):
    with pytest.raises(ValueError, match="stop_factor"):
        oe.TrainConfig(stop_factor=0.5)
    with pytest.raises(ValueError, match="kind must be one of"):
        oe.train("lstm", data, TINY)


def test_the_command_line_ships_the_curves_of_fig_5_8_beside_the_manifest(data, tmp_path):
    c = data.config
    out = tmp_path / "models"
    args = ["--kinds", "direct_mode", "--runs", "2", "--min-epochs", "2", "--max-epochs", "3", "--no-score"]
    args += ["--out", str(out), "--scenario", c.scenario, "--cache", c.cache_dir, "--duration", str(c.duration)]
    args += ["--grid", str(c.grid), "--n-val", str(c.n_val), "--n-test", str(c.n_test), "--processes", "1"]
    oe.main(args)
    manifest = json.loads((out / "obstacle_manifest.json").read_text())
    curves = json.loads((out / oe.CURVES_FILE).read_text())
    entry = manifest["estimators"]["direct_mode"]
    assert [len(run) for run in curves["direct_mode"]] == entry["epochs"]
    assert [min(run) for run in curves["direct_mode"]] == pytest.approx(entry["min_val_loss"], rel=1e-4)
