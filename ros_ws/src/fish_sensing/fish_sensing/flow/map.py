"""The map of eq. 6.39 from surface mode features X to field mode features Y, its data and training.

N(x) = W4 tanh(W3 tanh(W2 tanh(W1 x + b1) + b2) + b3) + b4 with 500, 1000, 1500 tanh units (eq. 6.39),
trained with Adam on the mean-squared error (eq. 6.41) and the early stopping of §6.4.4: every 10th
epoch the validation loss L_v is computed; the best weights are kept, and once 100 epochs have passed
training stops when L_v > 1.2 L_min.

Windows (``CaseSpec``): the DMD takes every ``stride``-th sample of the 0.1 D/U lateral line and field
(dt = 0.5 D/U by default), windows of m + 1 snapshots (m = 60: 30 D/U, about 3.5 shedding periods; the
seed's 100 and 50 at dt = 1 D/U would need longer runs than the 3 h budget of ``flow.dataset`` allows).

Mode selection (§6.4.1), with the search ranges recomputed on these flows from the training runs
(``case_data``; the values found go into the model's meta and the manifest):
- free: eq. 6.25's second harmonic is searched between the quantiles (10 %, 90 %) of the ratios
  angle(lambda_3) / angle(lambda_2) that the chapter's rule (ratio > 1.1, no upper limit) finds on the
  training windows' field DMD, widened by ``ratio_margin``;
- forced: the forcing and harmonic bands w dt +- hw dt, 2 w dt +- 2 hw dt (eqs. 6.28, 6.30, hw = 0.04 rad
  per D/U, the seed's 1.00..1.08 at dt = 1) and the unforced band from the dominant remaining field phase
  over the training windows plus ``band_margin`` dt (§6.4.1.2).

Reduced output basis. Y has (2a - 1)(3 P + 1) entries, tens of thousands for the field grid, and a
1500-wide output layer over it alone would exceed the 5 MB of a shipped model. So the network predicts
the coefficients of Y in a POD basis of the training targets: Y is centred, the entries of mode i
weighted by the RMS of its amplitude (so that the loss measures the error of the reconstructed field
psi_i alpha_i, ``fit_output_basis``), and projected on the leading ``basis_rank`` principal directions
(at most the number of training runs with run-mean targets). With 80 surface points, the 43 x 19 field
grid and a = 4, the forced map is about 4.9 MB.
The weights are stored in float16; the scores in the manifest are those of the stored (rounded) model.

Amplitude alignment (``CaseSpec.aligned``). After eqs. 6.31-6.32 the amplitudes of the oscillating modes
still turn with the window start b, surface and field alike. Both are rotated by the phase of the
surface amplitude of the same labelled mode (``modes.align``), so X and Y no longer depend on b for a
phase-locked flow, and the phase is put back after the map (``modes.unalign``).

Splits (§6.4.4): in every training run, ``windows_per_run`` window starts are drawn with the seed from
all valid starts (the whole recorded run), and a ``val_fraction`` of them, disjoint from the rest,
validate; the held-out runs (``CaseSpec.test_params``: free U* = 8, 15; forced A = 0.5, 0.8) are never
seen in training. Targets (``targets="run_mean"``, default): each training window's target is the mean Y
of its run's training windows (windows whose Y is an outlier among its run's, ``outlier_mad``, left out): in the aligned
frame a phase-locked run has one set of field modes, and what Y varies by from window to window is DMD
fitting noise the network would otherwise memorise. ``targets="window"`` is the chapter's.

    python -m fish_sensing.flow.map [--case free|forced|both] [--small] [--out fish_sensing/models]
"""

from __future__ import annotations

import argparse
import datetime
import io
import json
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from fish_sensing.flow import dataset, modes

HIDDEN = (500, 1000, 1500)
MAX_MODEL_BYTES = 5_000_000


@dataclass(frozen=True)
class CaseSpec:
    """Windows, DMD rank, selection and splits of one case (§6.3.2, §6.4.1, §6.4.4)."""

    case: str
    window: int  # m: snapshots in X (the window holds m + 1)
    stride: int  # sampling steps per DMD snapshot (dt_DMD = stride x the lateral line's interval)
    rank: int  # truncation r of the field DMD
    test_params: tuple[float, ...]  # the held-out runs (U* or A)
    windows_per_run: int = 0  # window starts drawn per run (train + val); 0: every valid start
    val_fraction: float = 0.2  # of each run's drawn starts, for validation
    targets: str = "run_mean"  # "run_mean" (denoised, see the module doc) or "window" (the chapter's)
    outlier_mad: float = 6.0  # training windows whose RMS scaled Y > their run's median + k MAD are dropped; 0: keep all
    horizon: float = 20.0  # reconstruction length [D/U] (§6.5)
    zero_tol: float = modes.ZERO_TOL  # [rad], eq. 6.24
    ratio: float = 1.1  # eq. 6.25: lower limit of the recomputed second-harmonic ratio range
    ratio_margin: float = 0.1  # added on both sides of the recomputed ratio range
    omega: float = 1.04  # forcing [rad per D/U] (forced case)
    band_half_width: float = 0.04  # [rad per D/U]: eq. 6.28, 1.00 < angle < 1.08 at dt = 1
    band_margin: float = 0.02  # [rad per D/U] (§6.4.1.2 at dt = 1)
    basis_rank: int = 32
    aligned: bool = True  # amplitudes in the surface amplitude's phase (modes.align)
    persistence: bool = True  # rank modes by |alpha| mean |lambda|^q (modes.mode_magnitude)
    seed: int = 2023

    def __post_init__(self):
        if self.case not in dataset.CASES:
            raise ValueError(f"case must be one of {dataset.CASES}, got {self.case!r}")
        if self.window < 3 or self.rank < 2 or self.stride < 1:
            raise ValueError(
                f"window must be >= 3, rank >= 2 and stride >= 1, got {self.window}, {self.rank}, {self.stride}"
            )
        if not self.test_params:
            raise ValueError("test_params must name at least one held-out run")
        if self.windows_per_run < 0 or not 0.0 < self.val_fraction < 1.0:
            raise ValueError(f"windows_per_run must be >= 0 and val_fraction in (0, 1), got {self}")
        if self.targets not in ("run_mean", "window"):
            raise ValueError(f"targets must be 'run_mean' or 'window', got {self.targets!r}")
        if not self.horizon > 0:
            raise ValueError(f"horizon must be positive [D/U], got {self.horizon}")

    def last_start(self, n_snapshots: int) -> int:
        """The last window start b with b + m <= M - 1."""
        return n_snapshots - 1 - self.window

    def is_test(self, param: float) -> bool:
        return any(abs(param - p) < 1e-9 for p in self.test_params)

    @classmethod
    def from_meta(cls, d: dict) -> CaseSpec:
        """The spec stored in a map's meta (lists back to tuples)."""
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def default_spec(case: str, small: bool = False) -> CaseSpec:
    """The windows and splits of §6.4.4 on ``flow.dataset``'s runs (50 D/U recorded at 0.1 D/U): m = 60 at
    dt = 0.5 D/U (30 D/U), 41 window starts per training run (every start; 8 validate), the test windows
    every start of the held-out runs whose 20 D/U horizon fits."""
    if case not in dataset.CASES:
        raise ValueError(f"case must be one of {dataset.CASES}, got {case!r}")
    if small:
        test = dataset.small_config(case, "").test
        return CaseSpec(case, window=12, stride=2, rank=10, test_params=test, horizon=2.0, basis_rank=4)
    test = dataset.full_config(case, "").test
    return CaseSpec(case, window=60, stride=5, rank=20, test_params=test, basis_rank=8)


# --- samples -------------------------------------------------------------------------------------


@dataclass
class CaseData:
    """The runs of a case (at the DMD interval) as matrices: S (ks, M) and F (3 P', M) per run, the mask,
    the selection rule and the values its ranges were recomputed from."""

    spec: CaseSpec
    runs: list
    mask: np.ndarray
    surface: list
    fields: list
    rule: object = None
    rule_values: list = field(default_factory=list)

    @property
    def params(self) -> list[float]:
        return [r.param for r in self.runs]

    @property
    def n_points(self) -> int:
        return int(self.mask.sum())

    @property
    def dt(self) -> float:
        """The DMD's snapshot interval [s]."""
        return self.runs[0].dt

    def run_index(self, param: float) -> int:
        for i, r in enumerate(self.runs):
            if abs(r.param - param) < 1e-9:
                return i
        raise ValueError(f"no run with parameter {param} (have {self.params})")

    def windows(self, i: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """Surface S (ks, m + 1) and field F (3 P', m + 1) of run i from snapshot b."""
        m = self.spec.window
        if not 0 <= b <= self.spec.last_start(self.runs[i].n_snapshots):
            raise ValueError(f"window start {b} outside [0, {self.spec.last_start(self.runs[i].n_snapshots)}]")
        return self.surface[i][:, b : b + m + 1], self.fields[i][:, b : b + m + 1]


def case_data(runs, spec: CaseSpec, mask: np.ndarray | None = None, rule=None) -> CaseData:
    """Matrices of the runs (at the DMD interval); the case's selection rule, recomputed from the training
    runs unless given (§6.4.1)."""
    if not runs:
        raise ValueError("no runs")
    if not any(not spec.is_test(r.param) for r in runs):
        raise ValueError(f"every run is held out ({spec.test_params}): nothing to train on")
    mask = modes.field_mask(runs) if mask is None else np.asarray(mask, bool)
    surface = [modes.surface_matrix(r.surface, r.ambient, r.rho, r.U) for r in runs]
    fields = [modes.field_matrix(r.pressure, r.velocity, mask, r.rho, r.U) for r in runs]
    data = CaseData(spec, list(runs), mask, surface, fields)
    need = spec.window + 2  # at least two window starts
    if min(r.n_snapshots for r in runs) < need:
        raise ValueError(
            f"runs have {min(r.n_snapshots for r in runs)} snapshots; windows of {spec.window} need {need}"
        )
    data.rule = _case_rule(data) if rule is None else rule
    return data


def _rule_windows(data: CaseData, per_run: int = 5):
    """Field windows of the training runs for recomputing the search ranges: ``per_run`` evenly spaced."""
    for i, r in enumerate(data.runs):
        if data.spec.is_test(r.param):
            continue
        for b in np.linspace(0, data.spec.last_start(r.n_snapshots), per_run).astype(int):
            yield data.windows(i, int(b))[1]


def _case_rule(data: CaseData):
    spec = data.spec
    m = spec.window if spec.persistence else None
    dt = data.dt / data.runs[0].time_unit  # [D/U]
    if spec.case == "free":
        # eq. 6.25 recomputed: the second harmonic's range from the ratios the chapter's rule finds
        ratios = [
            modes.harmonic_ratio(modes.field_dmd(fw, spec.rank), spec.zero_tol, spec.ratio, m)
            for fw in _rule_windows(data)
        ]
        data.rule_values = ratios
        lo, hi = modes.recompute_band(ratios, spec.ratio_margin, (0.1, 0.9), (spec.ratio, np.inf))
        return modes.HarmonicRule(spec.zero_tol, lo, hi)
    # forced (§6.4.1.2): forcing and harmonic bands from w dt; the unforced mode's band from the
    # dominant remaining phase of the field modes over the training runs
    known = modes.forcing_bands(spec.omega, dt, spec.band_half_width * dt)
    phases = [
        modes.dominant_phase(modes.field_dmd(fw, spec.rank), known, spec.zero_tol, m) for fw in _rule_windows(data)
    ]
    data.rule_values = phases
    band = modes.recompute_band(phases, spec.band_margin * dt)
    return modes.forced_rule(spec.omega, dt, band, spec.band_half_width * dt)


def split_starts(data: CaseData, split: str) -> list[tuple[int, int]]:
    """(run index, b) pairs of a split: train/val drawn per training run over the whole run (disjoint),
    test every start of every held-out run."""
    spec = data.spec
    if split not in ("train", "val", "test"):
        raise ValueError(f"split must be train, val or test, got {split!r}")
    if split == "test":
        return [
            (i, b)
            for i, r in enumerate(data.runs)
            if spec.is_test(r.param)
            for b in range(0, spec.last_start(r.n_snapshots) + 1)
        ]
    rng = np.random.default_rng(spec.seed)  # one draw per run serves both splits, so they are disjoint
    out = []
    for i, r in enumerate(data.runs):
        if spec.is_test(r.param):
            continue
        starts = np.arange(0, spec.last_start(r.n_snapshots) + 1)
        n = starts.size if spec.windows_per_run == 0 else min(spec.windows_per_run, starts.size)
        take = rng.permutation(starts)[:n]
        n_val = min(max(1, int(round(spec.val_fraction * n))), n - 1)
        out += [(i, int(b)) for b in np.sort(take[:n_val] if split == "val" else take[n_val:])]
    return out


def raw_modes(data: CaseData, starts) -> list[modes.WindowModes]:
    """Selected (not yet normalised) surface and field modes of the given windows."""
    out = []
    for i, b in starts:
        sw, fw = data.windows(i, b)
        out.append(modes.window_modes(sw, data.rule, fw, data.spec.rank, persistence=data.spec.persistence))
    return out


def features(wms, s_ref, f_ref, aligned: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """X (W, (2a-1)(ks+1)) and Y (W, (2a-1)(kf+1)) of eqs. 6.37-6.38 after phase normalisation.

    aligned: amplitudes rotated by the surface amplitude's phase (``modes.align``).
    """
    xs, ys = [], []
    for w in wms:
        s = modes.normalize_phase(w.surface, s_ref)
        f = modes.normalize_phase(w.field, f_ref)
        if aligned:
            ph = modes.surface_phase(s)
            s, f = modes.align(s, ph), modes.align(f, ph)
        xs.append(modes.feature_vector(s))
        ys.append(modes.feature_vector(f))
    return np.array(xs), np.array(ys)


# --- network -------------------------------------------------------------------------------------


class FlowMapNet(nn.Module):
    """Eq. 6.39: three tanh layers (500, 1000, 1500) and a linear output."""

    def __init__(self, n_in: int, n_out: int, hidden=HIDDEN):
        super().__init__()
        layers, prev = [], n_in
        for h in hidden:
            layers += [nn.Linear(prev, h), nn.Tanh()]
            prev = h
        layers.append(nn.Linear(prev, n_out))
        self.layers = nn.Sequential(*layers)

    def forward(self, x):
        return self.layers(x)


def _blocks(n: int, a: int) -> list[slice]:
    """Slices of Y (or X) per block: mode-1 entries, alpha_1, then per mode i > 1 its entries and its alpha."""
    out = [slice(0, n), slice(n, n + 1)]
    o = n + 1
    for _ in range(1, a):
        out += [slice(o, o + 2 * n), slice(o + 2 * n, o + 2 * n + 2)]
        o += 2 * n + 2
    return out


@dataclass
class FlowMap:
    """A trained map with its normalization and output basis; ``meta`` says how to build its inputs."""

    net: FlowMapNet
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: np.ndarray
    y_scale: np.ndarray
    basis: np.ndarray  # (dim Y, basis_rank), orthonormal columns in scaled-Y space
    meta: dict

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Y~ = N(X) for X (W, dim X) or (dim X,), back in the units of eq. 6.38."""
        x = np.atleast_2d(np.asarray(x, float))
        if x.shape[1] != self.x_mean.size:
            raise ValueError(f"feature vector of length {x.shape[1]}, the map takes {self.x_mean.size}")
        if not np.all(np.isfinite(x)):
            raise ValueError("surface features contain non-finite values")
        z = torch.as_tensor((x - self.x_mean) / self.x_std, dtype=torch.float32)
        with torch.no_grad():
            c = self.net(z).double().numpy()
        return c @ self.basis.T * self.y_scale + self.y_mean

    def save(self, path: Path) -> int:
        """Write the map (float16 weights and basis) and return the file size [bytes]."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        self.save_to(buf)
        path.write_bytes(buf.getvalue())
        return path.stat().st_size

    @classmethod
    def load(cls, path) -> FlowMap:
        """A map from a path or a binary file object written by save / save_to."""
        src = path if hasattr(path, "read") else Path(path)
        blob = torch.load(src, map_location="cpu", weights_only=True)
        meta = json.loads(blob["meta"])
        net = FlowMapNet(meta["n_in"], meta["n_basis"], tuple(meta["hidden"]))
        net.load_state_dict({k: v.float() for k, v in blob["state"].items()})
        net.eval()
        return cls(
            net,
            blob["x_mean"].double().numpy(),
            blob["x_std"].double().numpy(),
            blob["y_mean"].double().numpy(),
            blob["y_scale"].double().numpy(),
            blob["basis"].double().numpy(),
            meta,
        )

    def rounded(self) -> FlowMap:
        """The map as stored (float16 weights and basis), for scores that match the shipped file."""
        buf = io.BytesIO()
        self.save_to(buf)
        buf.seek(0)
        return FlowMap.load(buf)

    def save_to(self, buf) -> None:
        """Write the map to a binary file object: float16 weights and basis, float32 normalization."""
        state = {k: v.half() for k, v in self.net.state_dict().items()}
        torch.save(
            {
                "state": state,
                "x_mean": torch.as_tensor(self.x_mean),
                "x_std": torch.as_tensor(self.x_std),
                "y_mean": torch.as_tensor(self.y_mean, dtype=torch.float32),
                "y_scale": torch.as_tensor(self.y_scale, dtype=torch.float32),
                "basis": torch.as_tensor(self.basis, dtype=torch.float16),
                "meta": json.dumps(self.meta),
            },
            buf,
        )


@dataclass(frozen=True)
class TrainConfig:
    lr: float = 2e-4
    batch: int = 16
    max_epochs: int = 1500
    check_every: int = 10  # §6.4.4
    min_epochs: int = 100
    patience_ratio: float = 1.2
    seed: int = 2023
    threads: int = 1
    hidden: tuple[int, ...] = HIDDEN  # eq. 6.39; smaller only in tests
    weighting: str = "field"  # of the targets (fit_output_basis)


def replace_config(cfg: TrainConfig, **changes) -> TrainConfig:
    """A copy of a training configuration with some fields changed."""
    from dataclasses import replace

    return replace(cfg, **changes)


def fit_output_basis(y: np.ndarray, n: int, a: int, rank: int, weighting: str = "field"):
    """Centre, scale and POD-truncate training targets.

    weighting "block": each block (mode entries of mode i, its amplitude entries) divided by its
    training spread, so that mode shapes and amplitudes weigh alike; "field": the entries of mode i
    multiplied by the RMS of |alpha_i|, amplitudes left as they are, so that a unit error anywhere is
    a unit error of the reconstructed field psi_i alpha_i (a barely excited mode's shape, which the
    surface cannot tell, then costs little). Returns the mean, the scale per entry (z = (y - mean) /
    scale), the basis (dim, r) and the fraction of the scaled variance it holds.
    """
    if weighting not in ("block", "field"):
        raise ValueError(f"weighting must be 'block' or 'field', got {weighting!r}")
    mean = y.mean(axis=0)
    scale = np.ones(y.shape[1])
    blocks = _blocks(n, a)
    if weighting == "block":
        for sl in blocks:
            s = float(np.sqrt(np.mean((y[:, sl] - mean[sl]) ** 2)))
            scale[sl] = s if s > 1e-12 else 1.0
    else:
        for i in range(a):
            amp = y[:, blocks[2 * i + 1]]
            rms = float(np.sqrt(np.mean(np.sum(amp**2, axis=1))))
            scale[blocks[2 * i]] = 1.0 / rms if rms > 1e-12 else 1.0
        spread = float(np.sqrt(np.mean(((y - mean) / scale) ** 2)))
        scale *= spread if spread > 1e-12 else 1.0
    z = (y - mean) / scale
    u, s, vh = np.linalg.svd(z, full_matrices=False)
    r = min(rank, vh.shape[0])
    return mean, scale, vh[:r].T, float(np.sum(s[:r] ** 2) / np.sum(s**2))


def inliers(y: np.ndarray, n: int, a: int, k: float, y_ref: np.ndarray | None = None) -> np.ndarray:
    """(W,) bool: windows whose RMS of field-weighted, centred Y is <= median + k MAD over y_ref (default y).

    A DMD fit now and then returns a mode amplitude tens of times the usual (on the panel-method flows of
    issue 10 one window had |alpha_2| = 257 against a median of 4); such a window would be the first POD
    direction alone.
    """
    y_ref = y if y_ref is None else y_ref
    mean, scale, _, _ = fit_output_basis(y_ref, n, a, 1, "field")

    def rms(v):
        return np.sqrt(np.mean(((v - mean) / scale) ** 2, axis=1))

    e_ref = rms(y_ref)
    med = np.median(e_ref)
    return rms(y) <= med + k * np.median(np.abs(e_ref - med))


def inliers_by_run(y, run, n: int, a: int, k: float, y_ref=None, run_ref=None) -> np.ndarray:
    """(W,) bool: ``inliers`` of each run's windows among that run's (or its windows in y_ref, run_ref).

    Judged against all runs at once, a whole run whose field differs from the rest's (U* = 7, the
    largest response of U* = 1, 3, 7) would be an outlier.
    """
    y, run = np.asarray(y), np.asarray(run)
    y_ref, run_ref = (y, run) if y_ref is None else (np.asarray(y_ref), np.asarray(run_ref))
    keep = np.zeros(len(y), bool)
    for r in np.unique(run):
        if not np.any(run_ref == r):
            raise ValueError(f"run {r} has no reference windows to judge its outliers by")
        keep[run == r] = inliers(y[run == r], n, a, k, y_ref=y_ref[run_ref == r])
    return keep


def run_means(y: np.ndarray, run: np.ndarray) -> np.ndarray:
    """Each row of Y replaced by the mean of the rows of its run (the denoised targets of the module doc)."""
    run = np.asarray(run)
    out = np.empty_like(y)
    for r in np.unique(run):
        out[run == r] = y[run == r].mean(axis=0)
    return out


def train_map(
    x_t,
    y_t,
    x_v,
    y_v,
    n_field: int,
    a: int,
    basis_rank: int,
    cfg: TrainConfig = TrainConfig(),
    meta: dict | None = None,
    log=None,
) -> tuple[FlowMap, dict]:
    """Train eq. 6.39 on (X, Y) with early stopping (§6.4.4); returns the best map and a history."""
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    x_t, y_t, x_v, y_v = (np.asarray(v, float) for v in (x_t, y_t, x_v, y_v))
    if len(x_t) < 2 or len(x_v) < 1:
        raise ValueError(f"need >= 2 training and >= 1 validation samples, got {len(x_t)}, {len(x_v)}")
    x_mean = x_t.mean(axis=0)
    x_std = x_t.std(axis=0)
    x_std[x_std < 1e-9] = 1.0
    y_mean, y_scale, basis, energy = fit_output_basis(y_t, n_field, a, basis_rank, cfg.weighting)
    # coefficients of unit mean variance: Adam then needs no output weights of tens
    c_rms = float(np.sqrt(np.mean((((y_t - y_mean) / y_scale) @ basis) ** 2)))
    y_scale = y_scale * (c_rms if c_rms > 1e-12 else 1.0)

    def coeff(y):
        return torch.as_tensor(((y - y_mean) / y_scale) @ basis, dtype=torch.float32)

    xt = torch.as_tensor((x_t - x_mean) / x_std, dtype=torch.float32)
    xv = torch.as_tensor((x_v - x_mean) / x_std, dtype=torch.float32)
    ct, cv = coeff(y_t), coeff(y_v)
    val_mean_answer = float((cv**2).mean())  # the training mean of Y is the zero coefficient
    net = FlowMapNet(xt.shape[1], basis.shape[1], cfg.hidden)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    gen = torch.Generator().manual_seed(cfg.seed)
    best, best_state, best_epoch, history = np.inf, None, 0, []
    t0 = time.time()
    for epoch in range(1, cfg.max_epochs + 1):
        net.train()
        perm = torch.randperm(len(xt), generator=gen)
        for k in range(0, len(xt), cfg.batch):
            idx = perm[k : k + cfg.batch]
            opt.zero_grad()
            loss = ((net(xt[idx]) - ct[idx]) ** 2).mean()
            loss.backward()
            opt.step()
        if epoch % cfg.check_every:
            continue
        net.eval()
        with torch.no_grad():
            lv = float(((net(xv) - cv) ** 2).mean())
            lt = float(((net(xt) - ct) ** 2).mean())
        history.append((epoch, lt, lv))
        if log:
            log(f"epoch {epoch}: train {lt:.4g} val {lv:.4g}")
        if lv < best:
            best, best_epoch = lv, epoch
            best_state = {k: v.clone() for k, v in net.state_dict().items()}
        elif epoch >= cfg.min_epochs and lv > cfg.patience_ratio * best:
            break
    net.load_state_dict(best_state)
    net.eval()
    meta = dict(meta or {})
    meta.update(
        n_in=int(xt.shape[1]),
        n_basis=int(basis.shape[1]),
        hidden=list(cfg.hidden),
        n_field=int(n_field),
        a=a,
        weighting=cfg.weighting,
    )
    info = {
        "basis_energy": energy,
        "best_epoch": best_epoch,
        "epochs": history[-1][0],
        "val_loss": best,
        "val_loss_mean_answer": val_mean_answer,
        "train_seconds": time.time() - t0,
        "history": history,
    }
    return FlowMap(net, x_mean, x_std, y_mean, y_scale, basis, meta), info


def rule_meta(rule) -> dict:
    if isinstance(rule, modes.HarmonicRule):
        return {"kind": "harmonic", "zero_tol": rule.zero_tol, "ratio": rule.ratio, "ratio_max": rule.ratio_max}
    return {"kind": "bands", "zero_tol": rule.zero_tol, "bands": [list(b) for b in rule.bands]}


def rule_from_meta(m: dict):
    if m["kind"] == "harmonic":
        return modes.HarmonicRule(m["zero_tol"], m["ratio"], m.get("ratio_max", float("inf")))
    return modes.BandRule(tuple(tuple(b) for b in m["bands"]), m["zero_tol"])


def train_case(data: CaseData, cfg: TrainConfig = TrainConfig(), log=None) -> tuple[FlowMap, dict]:
    """References, features and training of one case; the map's meta carries all the node needs."""
    spec = data.spec
    tr_starts, va_starts = split_starts(data, "train"), split_starts(data, "val")
    tr, va = raw_modes(data, tr_starts), raw_modes(data, va_starts)
    s_ref = modes.reference_elements([w.surface for w in tr])
    f_ref = modes.reference_elements([w.field for w in tr])
    x_t, y_t = features(tr, s_ref, f_ref, spec.aligned)
    x_v, y_v = features(va, s_ref, f_ref, spec.aligned)
    run_t, run_v = np.array([i for i, _ in tr_starts]), np.array([i for i, _ in va_starts])
    n_field, a = data.n_points * 3, data.rule.a
    n_t, n_v = len(x_t), len(x_v)
    if spec.outlier_mad > 0:
        keep_t = inliers_by_run(y_t, run_t, n_field, a, spec.outlier_mad)
        keep_v = inliers_by_run(y_v, run_v, n_field, a, spec.outlier_mad, y_t, run_t)
        x_t, y_t, run_t, x_v, y_v = x_t[keep_t], y_t[keep_t], run_t[keep_t], x_v[keep_v], y_v[keep_v]
    if spec.targets == "run_mean":
        y_t = run_means(y_t, run_t)
    r0 = data.runs[0]
    meta = {
        "case": spec.case,
        "spec": asdict(spec),
        "rule": rule_meta(data.rule),
        "s_ref": s_ref.tolist(),
        "f_ref": f_ref.tolist(),
        "n_sensors": int(data.surface[0].shape[0]),
        "mask": data.mask.astype(int).tolist(),
        "grid_shape": list(r0.grid_shape),
        "grid_extent": [
            float(r0.points[:, 0].min()),
            float(r0.points[:, 0].max()),
            float(r0.points[:, 1].min()),
            float(r0.points[:, 1].max()),
        ],
        "dt": r0.dt,  # the DMD's snapshot interval [s]
        "sample_dt": r0.dt / spec.stride,  # the lateral line's interval [s]
        "rho": r0.rho,
        "U": r0.U,
        "D": r0.D,
        "train_params": [p for p in data.params if not spec.is_test(p)],
        "rule_values": [v for v in data.rule_values if v is not None],
    }
    # run-mean targets span at most (training runs - 1) directions about their mean: a wider basis holds noise
    rank = min(spec.basis_rank, len(np.unique(run_t))) if spec.targets == "run_mean" else spec.basis_rank
    fmap, info = train_map(x_t, y_t, x_v, y_v, n_field, a, rank, cfg, meta, log)
    info.update(
        n_train=len(x_t),
        n_val=len(x_v),
        dropped_outliers=[n_t - len(x_t), n_v - len(x_v)],
        filled_fraction=float(np.mean([w.field.filled.any() or w.surface.filled.any() for w in tr])),
    )
    return fmap, info


def shipped_folder() -> Path:
    """fish_sensing/models/ (the maps the node loads)."""
    return Path(__file__).resolve().parents[1] / "models"


def model_path(folder: Path, case: str) -> Path:
    return Path(folder) / f"flow_{case}.pt"


def main(argv=None):
    from fish_sensing.flow import reconstruction

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=(*dataset.CASES, "both"), default="both")
    ap.add_argument("--small", action="store_true", help="the small dataset of the tests (simulated if missing)")
    ap.add_argument("--out", default=str(shipped_folder()))
    ap.add_argument("--cache", default=None, help="dataset cache (default out/datasets/flow[_small])")
    ap.add_argument("--simulate", action="store_true", help="simulate runs missing from the cache")
    ap.add_argument("--processes", type=int, default=2, help="with --simulate or --small")
    ap.add_argument("--max-epochs", type=int, default=TrainConfig.max_epochs)
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = Path(a.out)
    manifest_path = out / "flow_manifest.json"
    for case in dataset.CASES if a.case == "both" else (a.case,):
        spec = default_spec(case, a.small)
        cfg = dataset.config(case, a.small, a.cache)
        runs = dataset.generate(cfg, a.processes, stride=spec.stride, cached_only=not (a.small or a.simulate))
        data = case_data(runs, spec)
        fmap, info = train_case(data, TrainConfig(max_epochs=a.max_epochs), log=lambda s: print(s, flush=True))
        size = fmap.save(model_path(out, case))
        if size >= MAX_MODEL_BYTES:
            print(f"warning: {model_path(out, case)} is {size} bytes (>= 5 MB)", file=sys.stderr)
        scores = reconstruction.evaluate(data, FlowMap.load(model_path(out, case)))
        # re-read: another case may have been trained meanwhile by another process
        manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
        manifest[case] = {
            "file": model_path(out, case).name,
            "bytes": size,
            "seed": TrainConfig.seed,
            "command": "python -m fish_sensing.flow.map " + " ".join(argv if argv is not None else sys.argv[1:]),
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "dataset": asdict(cfg),
            "spec": asdict(spec),
            "rule": rule_meta(data.rule),
            "training": {k: v for k, v in info.items() if k != "history"},
            "scores": scores.as_dict(),
            "output_basis": f"POD of amplitude-weighted Y ({fmap.meta.get('weighting')}), "
            f"{fmap.basis.shape[1]} coefficients (5 MB limit)",
            "targets": spec.targets,
        }
        manifest_path.parent.mkdir(parents=True, exist_ok=True)
        manifest_path.write_text(json.dumps(manifest, indent=1, default=str) + "\n")
        print(json.dumps({case: scores.as_dict()}), flush=True)


if __name__ == "__main__":
    main()
