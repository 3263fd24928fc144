"""Field data of chapter 6: pressure and velocity on a grid, sampled together with the lateral line.

Two cases, the analogues of §6.2.1 on the project's panel-method flows:

- ``free``: the ``obstacle`` scenario of fish_sim's registry (a plate upstream of a NACA 0018 pinned at
  its leading edge), the pin's spring k varied so that the reduced velocity U* = U / (f_n c) takes the
  values 1..15. f_n is *computed*, not measured: f_n = sqrt(k / I) / (2 pi) with I the foil's moment of
  inertia about the pin plus its added moment of inertia about the pin (the Kirchhoff added-mass
  matrix of the outline, ``kirchhoff.body_operators``, transported to the pin). The damper is set for a
  fixed damping ratio zeta = c / (2 sqrt(k I)) (0.2, as in §6.2.1).
- ``forced``: two NACA 0018 foils 2.5 chords apart (centroid to centroid) in a free stream, heaving in
  anti-phase, y_1 = A sin(w t), y_2 = -A sin(w t), A = 0.1..1.0 chords, w = 1.04 rad/s. Built from the
  panel library directly. The lateral line is on the downstream foil (body B of §6.3.1).

Each run records, every sampling interval, the lateral-line pressures (absolute Pa, 10 sensors) and the
field (pressure relative to the far field [Pa], velocity [m/s]) at the points of a fixed world grid;
points inside a body give NaN (they are dropped later, ``flow.modes.field_mask``). Runs are simulated in
parallel (2 processes by default), cached as one .npz per run under ``out/`` (named by a hash of all that
determines it) and seeded.

The field data are not shipped (tens of MB per case); they stay regenerable through the sweep runner.

    python -m fish_sensing.flow.dataset [--case free|forced|both] [--small] [--processes 2 | --ray [ADDRESS]]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from fish_sensing.data.executors import Executor, LocalPool, add_executor_arguments, executor_from_arguments
from fish_sensing.data.sweep import Job, run_sweep, save_arrays
from fish_sensing.paths import data_path
from fish_sim.models import P_ATM, pressure_sample  # absolute pressure, as the scenarios report it

CASES = ("free", "forced")


@dataclass(frozen=True)
class Grid:
    """A rectangular world grid: nx x ny points over [x0, x1] x [y0, y1] [m], x fastest."""

    x0: float
    x1: float
    y0: float
    y1: float
    nx: int
    ny: int

    def __post_init__(self):
        if not (self.x1 > self.x0 and self.y1 > self.y0 and self.nx >= 2 and self.ny >= 2):
            raise ValueError(f"grid needs x1 > x0, y1 > y0 and nx, ny >= 2, got {self}")

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nx)

    def points(self) -> np.ndarray:
        """(ny * nx, 2) world points, row-major over (y, x)."""
        xs = np.linspace(self.x0, self.x1, self.nx)
        ys = np.linspace(self.y0, self.y1, self.ny)
        return np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)


@dataclass(frozen=True)
class FreeConfig:
    """Free oscillation (the ``obstacle`` scenario): U* values, sampling, grid, seed."""

    u_star: tuple[float, ...] = tuple(float(u) for u in range(1, 16))
    b: float = 6.0  # plate centre upstream of the pin [m]
    d: float = 0.5  # plate offset [m]
    zeta: float = 0.2  # damping ratio (§6.2.1)
    transient: float = 4.0  # simulated before the first snapshot [s]
    n_snapshots: int = 260
    sample_rate: float = 40.0  # [Hz], the lateral-line rate of the scenario
    grid: Grid = Grid(-7.5, 4.5, -2.5, 3.0, 36, 16)
    scenario: str = "obstacle"
    scenario_values: tuple[tuple[str, object], ...] = ()
    seed: int = 2023
    cache_dir: str = "out/datasets/flow/free"

    def __post_init__(self):
        _check_common(self)
        if not all(u > 0 for u in self.u_star):
            raise ValueError(f"u_star values must be positive, got {self.u_star}")
        if not 0.0 <= self.zeta < 1.0:
            raise ValueError(f"zeta must be in [0, 1), got {self.zeta}")

    @property
    def params(self) -> tuple[float, ...]:
        return self.u_star


@dataclass(frozen=True)
class ForcedConfig:
    """Forced oscillation of tandem heaving foils (panel library directly)."""

    amplitudes: tuple[float, ...] = tuple(round(0.1 * i, 1) for i in range(1, 11))  # [chords]
    omega: float = 1.04  # [rad/s]
    gap: float = 2.5  # centroid to centroid [chords]
    chord: float = 1.0  # [m]
    U: float = 1.0  # free stream [m/s]
    density: float = 1.0
    n_panels: int = 48
    dt: float = 0.1  # simulation step [s]
    transient: float = 20.0  # [s]
    n_snapshots: int = 130
    sample_rate: float = 1.0  # [Hz]: one snapshot per convective time c/U, as in §6.4.1.2 (dt = 1)
    blob_radius: float = 0.05  # [chords]
    max_vortices: int = 150
    n_sensors: int = 10
    grid: Grid = Grid(-1.5, 7.5, -2.5, 2.5, 36, 16)
    seed: int = 2023
    cache_dir: str = "out/datasets/flow/forced"

    def __post_init__(self):
        _check_common(self)
        if not all(a >= 0 for a in self.amplitudes):
            raise ValueError(f"amplitudes must be >= 0, got {self.amplitudes}")
        for name in ("omega", "gap", "chord", "U", "density", "dt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        steps = 1.0 / (self.sample_rate * self.dt)
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(f"sample interval {1 / self.sample_rate} s must be a whole number of steps dt = {self.dt}")

    @property
    def params(self) -> tuple[float, ...]:
        return self.amplitudes


def _check_common(cfg):
    if cfg.n_snapshots < 3:
        raise ValueError(f"n_snapshots must be >= 3, got {cfg.n_snapshots}")
    if not (cfg.sample_rate > 0 and cfg.transient >= 0):
        raise ValueError(f"sample_rate must be > 0 and transient >= 0, got {cfg.sample_rate}, {cfg.transient}")


@dataclass(frozen=True)
class FlowRun:
    """One simulation's samples, M snapshots at interval ``dt`` [s].

    surface (M, ks) lateral-line pressures [Pa, absolute]; ambient [Pa]; pressure (M, P) field pressure
    relative to the far field [Pa]; velocity (M, P, 2) [m/s]; points (P, 2) world grid [m];
    param: U* (free) or A (forced); rho [kg/m^3], U [m/s] and chord [m] for non-dimensional forms;
    time_unit: c / U [s].
    """

    case: str
    param: float
    dt: float
    surface: np.ndarray
    ambient: float
    pressure: np.ndarray
    velocity: np.ndarray
    points: np.ndarray
    grid_shape: tuple[int, int]
    rho: float
    U: float
    chord: float
    extra: dict = field(default_factory=dict)

    @property
    def time_unit(self) -> float:
        return self.chord / self.U

    @property
    def n_snapshots(self) -> int:
        return self.surface.shape[0]


# --- free case -----------------------------------------------------------------------------------


def pin_inertia(outline, density: float, fluid_density: float, pin) -> tuple[float, float, float]:
    """Body and added moments of inertia about a body-frame pin point [kg m per m of span], and their sum.

    Body: I_c + m |r_c - pin|^2 (parallel axis). Added: V^T (rho M_a) V for the body-frame rigid velocity
    V = (pin_y, -pin_x, 1) of a unit rotation rate about the pin (the velocity of the body origin is
    omega z x (0 - pin)), M_a the Kirchhoff added-mass matrix about the body origin.
    """
    from fish_sim.physics.panel.kirchhoff import body_operators

    mass, centroid, j_c = outline.mass_properties(density)
    pin = np.asarray(pin, float)
    i_body = j_c + mass * float(np.sum((centroid - pin) ** 2))
    v = np.array([pin[1], -pin[0], 1.0])
    i_added = float(fluid_density * v @ body_operators(outline).added_mass @ v)
    return i_body, i_added, i_body + i_added


def free_spring(values: dict, u_star: float, zeta: float) -> tuple[float, float, float]:
    """Spring k [N m/rad], damper c [N m s/rad] and f_n [Hz] giving U* = U / (f_n c) at damping ratio zeta.

    f_n = sqrt(k / I) / (2 pi) with I = body + added moment of inertia about the leading-edge pin.
    """
    from fish_sim.physics.panel import geometry

    foil = geometry.naca4("0018", values["chord"], values["n_panels"])
    _, _, inertia = pin_inertia(foil, values["density"], values["density"], geometry.leading_edge(foil))
    f_n = values["U_inf"] / (u_star * values["chord"])
    k = inertia * (2.0 * math.pi * f_n) ** 2
    c = 2.0 * zeta * math.sqrt(k * inertia)
    return k, c, f_n


def simulate_free(cfg: FreeConfig, u_star: float) -> FlowRun:
    """One free-oscillation run through the registry API (validate, build, step, lateral_line)."""
    from fish_sim import scenario as scenarios
    from fish_sim.physics.panel.pressure import field as field_sample

    sc = scenarios.get(cfg.scenario)
    base = sc.validate({"b": cfg.b, "d": cfg.d, **dict(cfg.scenario_values)})
    k, c, f_n = free_spring(base, u_star, cfg.zeta)
    values = sc.validate({**base, "k": k, "c": c})
    model = sc.build(values, _run_seed(cfg.seed, u_star))
    return _record(
        model,
        cfg,
        lambda pts: field_sample(model.sim.flow, pts, model.dt),
        "free",
        u_star,
        values,
        {"k": k, "c": c, "f_n": f_n},
    )


def _steps_per_sample(dt: float, rate: float) -> int:
    n = 1.0 / (rate * dt)
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ValueError(f"sampling at {rate} Hz is not a whole number of model steps dt = {dt} s")
    return int(round(n))


def _record(model, cfg, sample_field, case, param, values, extra) -> FlowRun:
    per = _steps_per_sample(model.dt, cfg.sample_rate)
    for _ in range(int(round(cfg.transient / model.dt))):
        model.step(0.0)
    pts = cfg.grid.points()
    surf, pres, vel, angle = [], [], [], []
    with np.errstate(all="ignore"):  # points inside bodies give NaN, by design
        for i in range(cfg.n_snapshots):
            if i:
                for _ in range(per):
                    model.step(0.0)
            s = model.lateral_line()
            u, p = sample_field(pts)
            surf.append(s.pressure)
            pres.append(p)
            vel.append(u)
            angle.append(model.kinematics().heading)
    if not np.all(np.isfinite(surf)):
        raise FloatingPointError(f"{case} run {param}: lateral-line pressures diverged")
    return FlowRun(
        case=case,
        param=float(param),
        dt=per * model.dt,
        surface=np.asarray(surf),
        ambient=float(s.ambient),
        pressure=np.asarray(pres),
        velocity=np.asarray(vel),
        points=pts,
        grid_shape=cfg.grid.shape,
        rho=float(values["density"]),
        U=float(values["U_inf"]),
        chord=float(values["chord"]),
        extra={**extra, "heading": np.asarray(angle)},
    )


# --- forced case ---------------------------------------------------------------------------------


class TandemHeave:
    """Two foils pointing upstream, heaving in anti-phase in a free stream (model interface of a scenario).

    Body 0 upstream at the origin, body 1 ``gap`` chords downstream; the lateral line on body 1.
    """

    def __init__(self, cfg: ForcedConfig, amplitude: float, seed: int):
        from fish_sim.models import lateral_line_on
        from fish_sim.physics.panel import geometry
        from fish_sim.physics.panel.dynamics import Prescribed, heave
        from fish_sim.physics.panel.flow import FlowParams
        from fish_sim.physics.panel.simulation import RigidBody, Simulation

        c = cfg.chord
        foils = [geometry.naca4("0018", c, cfg.n_panels) for _ in range(2)]
        bodies = [RigidBody(f, density=cfg.density, name=n) for f, n in zip(foils, ("upstream", "downstream"))]
        a = amplitude * c
        mechanisms = [
            Prescribed(0, heave(a, cfg.omega, (0.0, 0.0, math.pi))),
            Prescribed(1, heave(-a, cfg.omega, (cfg.gap * c, 0.0, math.pi))),
        ]
        flow = FlowParams(
            density=cfg.density,
            free_stream=(cfg.U, 0.0),
            blob_radius=cfg.blob_radius * c,
            max_vortices=cfg.max_vortices,
        )
        self.sim = Simulation(bodies, mechanisms, flow)
        self.sensors = lateral_line_on(self.sim, 1, cfg.n_sensors, 0.0, seed)
        self.dt = cfg.dt
        self.values = {"density": cfg.density, "U_inf": cfg.U, "chord": c}

    @property
    def time(self) -> float:
        return self.sim.time

    def step(self, torque=0.0):
        self.sim.step(self.dt)

    def lateral_line(self):
        return pressure_sample(self.sensors, P_ATM)

    def kinematics(self):
        class _K:  # the downstream foil's heave stands in for the heading of the free case
            heading = float(self.sim.flow.kin[1].pose[1])

        return _K


def simulate_forced(cfg: ForcedConfig, amplitude: float) -> FlowRun:
    """One forced-oscillation run (panel library directly)."""
    from fish_sim.physics.panel.pressure import field as field_sample

    model = TandemHeave(cfg, amplitude, _run_seed(cfg.seed, amplitude))
    return _record(
        model, cfg, lambda pts: field_sample(model.sim.flow, pts, model.dt), "forced", amplitude, model.values, {}
    )


# --- cache and parallel generation -----------------------------------------------------------------


def _run_seed(seed: int, param: float) -> int:
    return int(hashlib.sha256(f"{seed}:{param:.6f}".encode()).hexdigest()[:8], 16)


def _config_json(cfg) -> str:
    return json.dumps(asdict(cfg), sort_keys=True, default=str)


def run_path(cfg, param: float) -> Path:
    """Cache file of one run: a hash of the configuration (minus cache_dir) and the parameter."""
    d = asdict(cfg)
    d.pop("cache_dir")
    key = hashlib.sha256((json.dumps(d, sort_keys=True, default=str) + f"|{param:.6f}").encode()).hexdigest()[:16]
    return data_path(cfg.cache_dir) / f"{param:.3f}_{key}.npz"


def run_arrays(run: FlowRun) -> dict[str, np.ndarray]:
    """The arrays of a run's cache file (fields as float32: they are only ever compared at that precision)."""
    return {
        "case": np.asarray(run.case),
        "param": np.asarray(run.param),
        "dt": np.asarray(run.dt),
        "surface": run.surface,
        "ambient": np.asarray(run.ambient),
        "pressure": run.pressure.astype(np.float32),
        "velocity": run.velocity.astype(np.float32),
        "points": run.points,
        "grid_shape": np.array(run.grid_shape),
        "rho": np.asarray(run.rho),
        "U": np.asarray(run.U),
        "chord": np.asarray(run.chord),
        "extra": np.asarray(json.dumps({k: np.asarray(v).tolist() for k, v in run.extra.items()})),
    }


def save_run(run: FlowRun, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    save_arrays(path, run_arrays(run), compress=True)


def load_run(path: Path) -> FlowRun:
    z = np.load(path, allow_pickle=False)
    return FlowRun(
        case=str(z["case"]),
        param=float(z["param"]),
        dt=float(z["dt"]),
        surface=z["surface"],
        ambient=float(z["ambient"]),
        pressure=z["pressure"].astype(float),
        velocity=z["velocity"].astype(float),
        points=z["points"],
        grid_shape=tuple(int(v) for v in z["grid_shape"]),
        rho=float(z["rho"]),
        U=float(z["U"]),
        chord=float(z["chord"]),
        extra={k: np.asarray(v) for k, v in json.loads(str(z["extra"])).items()},
    )


def _simulate(cfg, param: float) -> FlowRun:
    return simulate_free(cfg, param) if isinstance(cfg, FreeConfig) else simulate_forced(cfg, param)


def _simulate_job(cfg, param: float) -> dict[str, np.ndarray]:
    """Sweep worker: one run as the arrays of its cache file."""
    return run_arrays(_simulate(cfg, param))


def generate(
    cfg, processes: int = 2, progress: bool = True, retry_failed: bool = False, executor: Executor | None = None
) -> list[FlowRun]:
    """All runs of a case, simulated where not cached (sweep runner), in the order of ``cfg.params``.

    executor: default a local pool of ``processes`` spawned workers (spawn: callers such as
    flow.map have loaded torch, whose thread pools must not be forked). A diverged run is
    recorded with its diagnosis, left out, and tried again only with ``retry_failed``.
    """
    jobs = [Job(run_path(cfg, p).name, (cfg, p), {"param": p}) for p in cfg.params]
    result = run_sweep(
        jobs, _simulate_job, data_path(cfg.cache_dir), executor=executor or LocalPool(max(1, processes), "spawn"),
        retry_failed=retry_failed, progress=progress, desc=f"flow runs ({type(cfg).__name__})", compress=True,
    )  # fmt: skip
    if result.failed:
        print(f"flow.dataset: runs failed (diverged) and are left out: {list(result.failed)}", flush=True)
    return [load_run(result.paths[j.name]) for j in jobs if j.name in result.paths]


def small_config(case: str, cache_dir: str):
    """A tiny configuration for tests: 3 parameter values, short runs, a coarse grid."""
    if case == "free":
        return FreeConfig(
            u_star=(4.0, 8.0, 12.0),
            transient=0.5,
            n_snapshots=40,
            grid=Grid(-7.0, 3.0, -2.0, 2.5, 8, 5),
            scenario_values=(("n_panels", 32), ("max_vortices", 40)),
            cache_dir=cache_dir,
        )
    if case == "forced":
        return ForcedConfig(
            amplitudes=(0.2, 0.4, 0.6),
            n_panels=24,
            dt=0.25,
            transient=4.0,
            n_snapshots=30,
            max_vortices=40,
            grid=Grid(-1.5, 6.0, -2.0, 2.0, 8, 5),
            cache_dir=cache_dir,
        )
    raise ValueError(f"case must be one of {CASES}, got {case!r}")


def config(case: str, small: bool = False, cache_dir: str | None = None):
    """The full (or small) configuration of a case; cache_dir defaults to out/datasets/flow/<case>."""
    if case not in CASES:
        raise ValueError(f"case must be one of {CASES}, got {case!r}")
    root = cache_dir or f"out/datasets/flow/{case}{'_small' if small else ''}"
    if small:
        return small_config(case, root)
    return FreeConfig(cache_dir=root) if case == "free" else ForcedConfig(cache_dir=root)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=(*CASES, "both"), default="both")
    ap.add_argument("--small", action="store_true")
    add_executor_arguments(ap)
    ap.add_argument("--retry-failed", action="store_true", help="simulate runs that failed before again")
    ap.add_argument("--cache", default=None, help="cache directory (per case; default out/datasets/flow/<case>)")
    a = ap.parse_args(argv)
    executor = executor_from_arguments(a, start_method="spawn")
    try:
        for case in CASES if a.case == "both" else (a.case,):
            cfg = config(case, a.small, a.cache)
            runs = generate(cfg, retry_failed=a.retry_failed, executor=executor)
            print(
                json.dumps(
                    {
                        "case": case,
                        "runs": len(runs),
                        "snapshots": runs[0].n_snapshots,
                        "points": int(runs[0].points.shape[0]),
                        "cache": cfg.cache_dir,
                    }
                )
            )
    finally:
        executor.close()


if __name__ == "__main__":
    main()


__all__ = ["FreeConfig", "ForcedConfig", "Grid", "FlowRun", "generate", "config", "replace", "pin_inertia"]
