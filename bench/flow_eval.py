"""Flow reconstruction from surface pressure modes (chapter 6, issue 10): the shipped maps on the test runs.

For each case, the shipped map (fish_sensing/models/flow_<case>.pt) reconstructs the field of the
test run (free: U* = 15, extrapolation; forced: A = 0.5, interpolation) from the lateral line alone,
over 20 time units c / U from every 5th test window, and the mode oracle (the true labelled field
modes of the same windows) does the same. Reported per case (keys ``free``, ``forced``):
  rel_l2_pressure, rel_l2_velocity                 ||F - F~|| / ||F|| of the reconstruction [-]
  oracle_rel_l2_pressure, oracle_rel_l2_velocity   the same for the oracle [-]
  within_bound                                     reconstruction <= 1.5 x oracle (forced), 2 x (free), both fields
  mean_answer_rel_l2_*                             a map that always answers the training mean of Y
  test_run_mean_rel_l2_*                           a map that always answers the test run's own mean Y
                                                   (from the true field): the best any answer constant
                                                   over a run can do, so what a map of the flow's
                                                   regime could gain over the mean answer
and figures like Figs. 6.9-6.12 under out/figures/flow/ (true vs reconstructed pressure and u at
t0, t0 + 10, t0 + 20). The datasets are generated (and cached under out/datasets/flow/) if missing:
unlike the wake and obstacle data, the field data of chapter 6 are not shipped (tens of MB per case),
so on another machine they are simulated again and the chaotic runs differ in detail.
Last line: one JSON object.

Run:  OMP_NUM_THREADS=1 .venv/bin/python bench/flow_eval.py [--case free|forced|both] [--models DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("fish_sim", "fish_sensing"):
    sys.path.insert(0, str(ROOT / "ros_ws" / "src" / pkg))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from fish_sensing.flow import dataset as flow_dataset  # noqa: E402
from fish_sensing.flow import map as flow_map  # noqa: E402
from fish_sensing.flow import reconstruction as flow_reconstruction  # noqa: E402

BOUND = {"free": 2.0, "forced": 1.5}


def test_run_mean(data, fmap) -> np.ndarray:
    """Mean Y of the test run's windows (true field modes, the map's references and frame, outliers left out)."""
    spec = data.spec
    wms = flow_map.raw_modes(data, flow_map.split_starts(data, "test"))
    _, y = flow_map.features(wms, np.asarray(fmap.meta["s_ref"]), np.asarray(fmap.meta["f_ref"]), spec.aligned)
    if spec.outlier_mad > 0:
        y = y[flow_map.inliers(y, 3 * data.n_points, data.rule.a, spec.outlier_mad)]
    return y.mean(axis=0)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=(*flow_dataset.CASES, "both"), default="both")
    ap.add_argument("--models", default=str(flow_map.shipped_folder()))
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--figures", default=str(ROOT / "out" / "figures" / "flow"))
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = {}
    for case in flow_dataset.CASES if a.case == "both" else (a.case,):
        t0 = time.time()
        fmap = flow_map.FlowMap.load(flow_map.model_path(Path(a.models), case))
        cfg = flow_dataset.config(case, cache_dir=str(ROOT / "out" / "datasets" / "flow" / case))
        runs = flow_dataset.generate(cfg, a.processes)
        spec = flow_map.CaseSpec(**{k: tuple(v) if isinstance(v, list) else v for k, v in fmap.meta["spec"].items()})
        data = flow_map.case_data(runs, spec, mask=fmap.meta["mask"], rule=flow_map.rule_from_meta(fmap.meta["rule"]))
        t1 = time.time()
        s = flow_reconstruction.evaluate(data, fmap)
        # the map that always answers the training mean of Y (in the aligned phase frame): what the
        # network adds beyond it is the difference
        blind = flow_map.FlowMap(
            fmap.net, fmap.x_mean, fmap.x_std, fmap.y_mean, fmap.y_scale, fmap.basis * 0, fmap.meta
        )
        mean_answer = flow_reconstruction.evaluate(data, blind)
        own = flow_map.FlowMap(
            fmap.net, fmap.x_mean, fmap.x_std, test_run_mean(data, fmap), fmap.y_scale, fmap.basis * 0, fmap.meta
        )
        own_mean = flow_reconstruction.evaluate(data, own)
        figs = flow_reconstruction.figures(data, fmap, Path(a.figures))
        ok = (
            s.rel_l2_pressure <= BOUND[case] * s.oracle_rel_l2_pressure
            and s.rel_l2_velocity <= BOUND[case] * s.oracle_rel_l2_velocity
        )
        out[case] = {
            **{k: round(v, 4) if isinstance(v, float) else v for k, v in s.as_dict().items()},
            "mean_answer_rel_l2_pressure": round(mean_answer.rel_l2_pressure, 4),
            "mean_answer_rel_l2_velocity": round(mean_answer.rel_l2_velocity, 4),
            "test_run_mean_rel_l2_pressure": round(own_mean.rel_l2_pressure, 4),
            "test_run_mean_rel_l2_velocity": round(own_mean.rel_l2_velocity, 4),
            "bound": BOUND[case],
            "within_bound": bool(ok),
            "test_param": spec.test_param,
            "model_bytes": flow_map.model_path(Path(a.models), case).stat().st_size,
            "data_seconds": round(t1 - t0, 1),
            "eval_seconds": round(time.time() - t1, 1),
            "figures": [str(p) for p in figs],
        }
        print(f"{case}: {json.dumps(out[case])}", flush=True)
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
