"""Flow reconstruction of eq. 6.42 from the lateral line, its errors, and the figures of Figs. 6.9-6.12.

From a surface window: delay-embedded exact DMD, the labelled surface modes, phase normalization,
X (eq. 6.37), Y~ = N(X) (eq. 6.39), the field modes and amplitudes unpacked from Y~, the eigenvalues
taken from the surface (eq. 6.36, on the unit circle), and F~_{b+q} (eq. 6.42). The *oracle* projects
the true labelled field modes (truncated DMD of the true field window, same selection) the same way:
the best an a-mode reconstruction can do, so that mapping error and truncation error are told apart.

Errors are relative L2 norms over all grid points and the ``horizon`` (20 time units c / U), summed
over the test windows: ||F - F~|| / ||F|| separately for the pressure rows and the velocity rows.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from fish_sensing.flow import modes as flow_modes


@dataclass(frozen=True)
class Scores:
    """Relative L2 errors [-] of the map's and the oracle's reconstructions over the test windows."""

    rel_l2_pressure: float
    rel_l2_velocity: float
    oracle_rel_l2_pressure: float
    oracle_rel_l2_velocity: float
    n_windows: int
    horizon_snapshots: int

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Fields:
    """Reconstructed fields on the grid (ny, nx [, k]): pressure [Pa, relative to p_inf], u, v [m/s]; NaN in bodies."""

    pressure: np.ndarray
    u: np.ndarray
    v: np.ndarray


class Reconstructor:
    """The shipped map in use: surface samples in, field modes and fields out (what the node calls)."""

    def __init__(self, fmap):
        from fish_sensing.flow.map import rule_from_meta

        self.map = fmap
        m = fmap.meta
        self.spec = m["spec"]
        self.rule = rule_from_meta(m["rule"])
        self.s_ref = np.asarray(m["s_ref"], int)
        self.mask = np.asarray(m["mask"], bool)
        self.grid_shape = tuple(m["grid_shape"])
        self.n_points = int(self.mask.sum())
        self.n_sensors = int(m["n_sensors"])
        self.dt = float(m["dt"])
        self.rho, self.U, self.chord = float(m["rho"]), float(m["U"]), float(m["chord"])
        self.window = int(self.spec["window"])
        self.delays = int(self.spec["delays"])

    @property
    def samples_needed(self) -> int:
        """Surface samples per window: m + d."""
        return self.window + self.delays

    def surface_modes(self, samples: np.ndarray, ambient: float) -> flow_modes.ModeSet:
        """Labelled, normalized surface modes of a window of absolute pressures (m + d, ks) [Pa]."""
        samples = np.asarray(samples, float)
        if samples.shape != (self.samples_needed, self.n_sensors):
            raise ValueError(
                f"surface window must be ({self.samples_needed}, {self.n_sensors}) samples, got {samples.shape}"
            )
        if not np.all(np.isfinite(samples)) or not np.isfinite(ambient):
            raise ValueError("surface window contains non-finite pressures")
        s = flow_modes.surface_matrix(samples, ambient, self.rho, self.U)
        wm = flow_modes.window_modes(
            s, self.rule, delays=self.delays, s_ref=self.s_ref, persistence=bool(self.spec["persistence"])
        )
        return wm.surface

    def field_modes(self, surface: flow_modes.ModeSet) -> tuple[np.ndarray, np.ndarray]:
        """Estimated field modes (3 P', a) and amplitudes (a,) from the map (eqs. 6.39, 6.38)."""
        ph = flow_modes.surface_phase(surface)
        aligned = bool(self.spec.get("aligned", False))
        x = flow_modes.feature_vector(flow_modes.align(surface, ph) if aligned else surface)
        y = self.map.predict(x)[0]
        modes, amps = flow_modes.unpack_features(y, 3 * self.n_points, surface.a)
        return modes, (flow_modes.unalign(amps, ph) if aligned else amps)

    def project(self, samples: np.ndarray, ambient: float, q) -> np.ndarray:
        """F~_{b+q} (3 P', len(q)), non-dimensional, b the window's first field time (eq. 6.42)."""
        s = self.surface_modes(samples, ambient)
        modes, amps = self.field_modes(s)
        return flow_modes.project(modes, s.eigenvalues, amps, q, unit=True)

    def fields(self, f: np.ndarray) -> Fields:
        """Grids (ny, nx, k) in physical units from non-dimensional field columns (3 P', k)."""
        p, vel = flow_modes.split_field(f, self.n_points)
        ny, nx = self.grid_shape
        out = []
        for rows, scale in ((p, self.rho * self.U**2), (vel[: self.n_points], self.U), (vel[self.n_points :], self.U)):
            g = np.full((ny * nx, rows.shape[1]), np.nan)
            g[self.mask] = rows * scale
            out.append(g.reshape(ny, nx, -1))
        return Fields(*out)


def horizon_snapshots(data) -> int:
    """Snapshots in the reconstruction horizon: horizon [c / U] / dt."""
    r = data.runs[0]
    return int(round(data.spec.horizon * r.time_unit / r.dt))


def _errors(true, pred, n):
    tp, tv = flow_modes.split_field(true, n)
    pp, pv = flow_modes.split_field(pred, n)
    return (np.sum((tp - pp) ** 2), np.sum(tp**2), np.sum((tv - pv) ** 2), np.sum(tv**2))


def reconstruct_window(data, rec: Reconstructor, i: int, b: int, nq: int):
    """True, mapped and oracle fields F_{b..b+nq} (3 P', nq + 1) for run i, window start b."""
    sw, fw = data.windows(i, b)
    q = np.arange(nq + 1)
    true = data.fields[i][:, b : b + nq + 1]
    s = flow_modes.window_modes(
        sw, rec.rule, delays=rec.delays, s_ref=rec.s_ref, persistence=bool(rec.spec["persistence"])
    ).surface
    modes, amps = rec.field_modes(s)
    pred = flow_modes.project(modes, s.eigenvalues, amps, q, unit=True)
    m = fw.shape[1] - 1 if rec.spec["persistence"] else None
    f = flow_modes.select(flow_modes.field_dmd(fw, data.spec.rank), rec.rule, m)
    oracle = flow_modes.project(f.modes, f.eigenvalues, f.amplitudes, q)
    return true, pred, oracle


def evaluate(data, fmap, stride: int = 5) -> Scores:
    """Scores of a map on the test run of a case (every ``stride``-th test window)."""
    from fish_sensing.flow.map import split_starts

    rec = Reconstructor(fmap)
    nq = horizon_snapshots(data)
    acc = np.zeros(4)
    acc_o = np.zeros(4)
    starts = [(i, b) for i, b in split_starts(data, "test") if b + nq <= data.runs[i].n_snapshots - 1][::stride]
    if not starts:
        raise ValueError("no test window fits the reconstruction horizon")
    for i, b in starts:
        true, pred, oracle = reconstruct_window(data, rec, i, b, nq)
        acc += _errors(true, pred, data.n_points)
        acc_o += _errors(true, oracle, data.n_points)
    return Scores(
        rel_l2_pressure=float(np.sqrt(acc[0] / acc[1])),
        rel_l2_velocity=float(np.sqrt(acc[2] / acc[3])),
        oracle_rel_l2_pressure=float(np.sqrt(acc_o[0] / acc_o[1])),
        oracle_rel_l2_velocity=float(np.sqrt(acc_o[2] / acc_o[3])),
        n_windows=len(starts),
        horizon_snapshots=nq,
    )


def figures(data, fmap, folder: Path, label: str | None = None) -> list[Path]:
    """True vs reconstructed pressure and horizontal velocity at t0, t0 + 10, t0 + 20 time units (Figs. 6.9-6.12)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fish_sensing.flow.map import split_starts

    rec = Reconstructor(fmap)
    nq = horizon_snapshots(data)
    i, b = split_starts(data, "test")[0]
    true, pred, _ = reconstruct_window(data, rec, i, b, nq)
    ft, fp = rec.fields(true), rec.fields(pred)
    run = data.runs[i]
    ext = (run.points[:, 0].min(), run.points[:, 0].max(), run.points[:, 1].min(), run.points[:, 1].max())
    steps = [0, nq // 2, nq]
    label = label or f"{data.spec.case}_{run.param:g}"
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, t_grid, p_grid, unit in (("pressure", ft.pressure, fp.pressure, "Pa"), ("u", ft.u, fp.u, "m/s")):
        fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True, sharey=True)
        lo, hi = np.nanpercentile(t_grid[..., steps], [2, 98])
        for row, k in enumerate(steps):
            for col, (g, what) in enumerate(((t_grid, "true"), (p_grid, "reconstructed"))):
                ax = axes[row, col]
                im = ax.imshow(g[..., k], origin="lower", extent=ext, vmin=lo, vmax=hi, cmap="RdBu_r", aspect="equal")
                t = k * run.dt / run.time_unit
                ax.set_title(f"{what} {name}, t0 + {t:.0f} c/U")
        fig.colorbar(im, ax=axes, shrink=0.6, label=f"{name} [{unit}]")
        path = folder / f"{label}_{name}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        out.append(path)
    return out
