"""How much of the obstacle's position the features of §5.4 hold (issue 9 diagnostics).

A network-free check of the direct-mode features: an extra-trees regressor (scikit-learn, a
benchmark-only dependency from out/bench-site, see requirements/bench.txt) is fitted on the
training windows of S (3600, seed 0) and scored on the testing windows of bench/koopman_eval.py
(760, seed 5), for three feature sets:
  Z      eq. 5.28 (unit-norm |phi_1..3|, |lambda_1..3|, angle lambda_1..3): what direct mode sees
  rms    the standard deviation of each sensor over the window: the amplitude, which Z drops
  Z_rms  both
Reported per coordinate, [m^2]: `feature_mse` {Z, rms, Z_rms} x {b, d, total}; `variance` of b and
d over the test windows; `baseline_mse` (the training mean); `band_filled_fraction`, the share of
test windows in which a phase band of §5.4.2 had no eigenvalue and the nearest was taken.
If trees on Z stay far above the direct-mode bound (0.2 x baseline), no network on Z reaches it.
Last line: one JSON object.

Run:  OMP_NUM_THREADS=1 .venv/bin/python bench/koopman_information.py
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
try:
    from fish_sensing import dmd
    from fish_sensing import obstacle_estimators as oe
    from fish_sensing.obstacle_dataset import Sampler, add_config_arguments, config_from_arguments, generate
except ImportError:  # no colcon overlay sourced: use the source tree
    for pkg in ("fish_sensing", "fish_sim"):
        sys.path.insert(0, str(ROOT / "ros_ws" / "src" / pkg))
    from fish_sensing import dmd
    from fish_sensing import obstacle_estimators as oe
    from fish_sensing.obstacle_dataset import Sampler, add_config_arguments, config_from_arguments, generate


def features(windows: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The three feature sets (k, ...) of windows (k, n, L), and which bands were filled (k, 3)."""
    z, filled = [], []
    for w in windows:
        modes = dmd.sort_modes(dmd.exact_dmd(w))
        z.append(dmd.feature_vector(modes))
        filled.append(modes.filled)
    z = np.array(z)
    rms = windows.std(axis=2)
    return {"Z": z, "rms": rms, "Z_rms": np.hstack([z, rms])}, np.array(filled)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_config_arguments(ap)
    ap.add_argument("--processes", type=int, default=2, help="simulations in parallel if data are missing")
    ap.add_argument("--trees", type=int, default=200)
    args = ap.parse_args(argv)
    site = ROOT / "out" / "bench-site"
    if site.is_dir():
        sys.path.insert(0, str(site))
    try:
        from sklearn.ensemble import ExtraTreesRegressor
    except ImportError as err:
        sys.exit(f"scikit-learn not importable ({err}); see requirements/bench.txt")
    t0 = time.perf_counter()
    data = generate(config_from_arguments(args), processes=args.processes, splits=("train", "test"))
    sampler = Sampler()
    train = sampler.sample(data.train, 3600, np.random.default_rng(0))
    test = oe.testing_windows(data, sampler)
    f_train, _ = features(train.pressure)
    f_test, filled = features(test.pressure)
    out = {}
    for name in f_train:
        model = ExtraTreesRegressor(args.trees, min_samples_leaf=3, n_jobs=1, random_state=0)
        err = ((model.fit(f_train[name], train.targets).predict(f_test[name]) - test.targets) ** 2).mean(axis=0)
        out[name] = {"b": float(err[0]), "d": float(err[1]), "total": float(err.sum())}
        print(f"{name:6s} b {err[0]:.3f} d {err[1]:.4f} total {err.sum():.3f} [m^2]", flush=True)
    var = test.targets.var(axis=0)
    report = {
        "feature_mse": out,
        "variance": {"b": float(var[0]), "d": float(var[1])},
        "baseline_mse": oe.baseline_mse(data, test),
        "band_filled_fraction": filled.mean(axis=0).tolist(),
        "seconds": round(time.perf_counter() - t0, 1),
    }
    print(json.dumps(report))


if __name__ == "__main__":
    main()
