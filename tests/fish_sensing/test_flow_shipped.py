"""The shipped chapter-6 maps (fish_sensing/models/flow_<case>.pt): they load, fit the 5 MB limit, match
their manifest, and turn a lateral-line window into finite, oscillating fields on their grid.

The field data they were trained on are not shipped (``flow.dataset`` regenerates them), so the window
here is synthetic: a mean and oscillations at the frequencies that the map's selection rule labels."""

import json

import numpy as np
import pytest

from fish_sensing.flow import map as flow_map
from fish_sensing.flow import modes, reconstruction

FOLDER = flow_map.shipped_folder()


def synthetic_samples(rec: reconstruction.Reconstructor, ambient: float) -> np.ndarray:
    """Absolute pressures (samples_needed, ks) [Pa] with the phases per DMD snapshot the rule expects."""
    if isinstance(rec.rule, modes.HarmonicRule):
        w = 0.44  # the free case's shedding, 0.137 D/U at 0.5 D/U per snapshot, and its harmonic
        phases = [w, 2 * w]
    else:
        phases = [0.5 * (lo + hi) for lo, hi in rec.rule.bands]
    rng = np.random.default_rng(0)
    n = rec.n_sensors
    theta = np.linspace(0, 2 * np.pi, n, endpoint=False)
    t = np.arange(rec.samples_needed) / rec.stride  # in DMD snapshots
    cp = -0.3 + 0.5 * np.cos(theta)[None, :] * np.ones((t.size, 1))
    for k, ph in enumerate(phases):
        shape = np.cos((k + 1) * theta + rng.uniform(0, 2 * np.pi)) / (k + 1)
        cp = cp + np.outer(np.cos(ph * t), shape) + 0.3 * np.outer(np.sin(ph * t), np.roll(shape, 7))
    return ambient + rec.rho * rec.U**2 * cp


@pytest.mark.parametrize("case", ["free", "forced"])
def test_shipped_map_loads_matches_its_manifest_and_reconstructs_a_window(case):
    path = flow_map.model_path(FOLDER, case)
    entry = json.loads((FOLDER / "flow_manifest.json").read_text())[case]
    assert entry["file"] == path.name and path.stat().st_size == entry["bytes"] < flow_map.MAX_MODEL_BYTES
    fmap = flow_map.FlowMap.load(path)
    rec = reconstruction.Reconstructor(fmap)
    assert fmap.meta["case"] == case and rec.n_sensors == 80 and rec.grid_shape == (19, 43)
    assert entry["rule"] == fmap.meta["rule"]
    # the scores it was shipped with are inside issue 23's bounds (bench/flow_eval.py measures them)
    s, bound = entry["scores"], {"free": 2.0, "forced": 1.5}[case]
    for field in ("pressure", "velocity"):
        assert s[f"rel_l2_{field}"] <= bound * s[f"oracle_rel_l2_{field}"]
    ambient = 101325.0
    q = np.arange(0, 41)
    f = rec.project(synthetic_samples(rec, ambient), ambient, q)
    assert f.shape == (3 * rec.n_points, q.size) and np.all(np.isfinite(f))
    grids = rec.fields(f)
    assert grids.pressure.shape == (19, 43, q.size)
    inside = ~rec.mask.reshape(rec.grid_shape)
    assert np.all(np.isnan(grids.u[inside])) and np.all(np.isfinite(grids.u[~inside]))
    assert np.std(grids.pressure[~inside], axis=-1).max() > 0  # the field turns with the surface
