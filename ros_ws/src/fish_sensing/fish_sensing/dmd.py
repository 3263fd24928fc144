"""Dynamic mode decomposition (§5.3.2) and the mode features of §5.4.2.

Snapshots are the columns of a data matrix ``(n, m)``: n observables (sensors or mesh points),
m equally spaced times. Two algorithms:

- ``exact_dmd``: the full operator K = Y X^+ (eq. 5.9) and its eigen-decomposition (eq. 5.10),
  for few observables such as the 10 lateral-line sensors;
- ``truncated_dmd``: "standard" DMD through a rank-r SVD of X (eqs. 5.15-5.19), for field data
  where n is large;
- ``exact_dmd_svd``: the nonzero spectrum of the same K as ``exact_dmd`` with its exact modes, for
  windows of fewer snapshots than observables (the 80 surface points of chapter 6).

Both return mode amplitudes alpha (eqs. 5.14 and 5.21). ``sort_modes`` picks the three labelled
modes of §5.4.2 and ``feature_vector`` builds Z of eq. 5.28. ``dominant_mode`` names the
oscillating mode of largest |alpha| (frequency, growth rate), for the analysis of how a window's
spectrum moves with the obstacle (bench/koopman_eval.py). Plain numpy; no ROS.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Phase bands [rad] of the labelled modes phi_2 and phi_3 (§5.4.2); phi_1 has phase 0.
PHASE_BANDS = ((0.0, 0.6), (0.6, 1.2))


@dataclass(frozen=True)
class DMDResult:
    """A decomposition of snapshots: z_q ~ modes @ (eigenvalues**q * amplitudes) (eq. 5.13).

    eigenvalues: (r,) complex discrete-time eigenvalues Lambda [-];
    modes: (n, r) complex, columns of unit L2 norm (Phi, or Psi for field data);
    amplitudes: (r,) complex alpha = Phi^+ z_0 (eqs. 5.14, 5.21), in the units of the data;
    operator: the matrix whose eigenvectors were taken: K_s (n, n) for exact DMD, A~ (r, r) for
    truncated DMD.
    """

    eigenvalues: np.ndarray
    modes: np.ndarray
    amplitudes: np.ndarray
    operator: np.ndarray

    def reconstruct(self, q) -> np.ndarray:
        """Snapshots q steps after z_0 (eq. 5.13), real part; q scalar or (k,) gives (n,) or (n, k)."""
        q = np.asarray(q)
        powers = self.eigenvalues[:, None] ** np.atleast_1d(q)[None, :]
        z = self.modes @ (powers * self.amplitudes[:, None])
        return z.real[:, 0] if q.ndim == 0 else z.real


@dataclass(frozen=True)
class DominantMode:
    """The oscillating mode of largest |alpha| in a decomposition (one of its conjugate pair).

    frequency [Hz] = |arg Λ| / (2π Δt); growth_rate [1/s] = ln|Λ| / Δt (negative: decaying);
    amplitude = |alpha| [data units]; eigenvalue Λ (eq. 5.10) and its index in the result.
    """

    frequency: float
    growth_rate: float
    amplitude: float
    eigenvalue: complex
    index: int


@dataclass(frozen=True)
class SortedModes:
    """The three labelled modes of §5.4.2: zero phase, phase in (0, 0.6], phase in (0.6, 1.2].

    modes (n, 3) complex, eigenvalues (3,), amplitudes (3,), index (3,) into the unsorted result;
    filled (3,) bool: True where no eigenvalue fell in the band and the nearest one was taken.
    """

    modes: np.ndarray
    eigenvalues: np.ndarray
    amplitudes: np.ndarray
    index: np.ndarray
    filled: np.ndarray


def snapshot_pairs(data: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shifted matrices X = [z_1 .. z_{m-1}], Y = [z_2 .. z_m] of §5.3.2."""
    data = np.asarray(data)
    if data.ndim != 2:
        raise ValueError(f"snapshots must be a 2-D array (observables, times), got shape {data.shape}")
    n, m = data.shape
    if m < 2:
        raise ValueError(f"DMD needs at least 2 snapshots, got {m}")
    if n < 1:
        raise ValueError("DMD needs at least one observable")
    if not np.all(np.isfinite(data)):
        raise ValueError("snapshots contain non-finite values")
    return data[:, :-1], data[:, 1:]


def _amplitudes(modes: np.ndarray, z0: np.ndarray) -> np.ndarray:
    # alpha = Phi^{-1} z_0; least squares, because Phi can be singular (repeated eigenvalues)
    # and, for truncated DMD, is not square.
    return np.linalg.lstsq(modes, z0.astype(complex), rcond=None)[0]


def _unit_columns(modes: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(modes, axis=0)
    norms[norms == 0.0] = 1.0
    return modes / norms


def exact_dmd(data: np.ndarray, z0_index: int = 0) -> DMDResult:
    """Exact DMD of snapshots (n, m): K_s = Y X^+ (eq. 5.9), K_s Phi = Lambda Phi (eq. 5.10).

    Modes have unit L2 norm (§5.3.2); amplitudes alpha = Phi^+ z_{z0_index} (eq. 5.14).
    """
    x, y = snapshot_pairs(data)
    data = np.asarray(data, dtype=float)
    k = y @ np.linalg.pinv(x)
    eigenvalues, modes = np.linalg.eig(k)
    modes = _unit_columns(modes)
    return DMDResult(eigenvalues, modes, _amplitudes(modes, data[:, z0_index]), k)


def exact_dmd_svd(data: np.ndarray, rtol: float = 1e-10, z0_index: int = 0) -> DMDResult:
    """Exact DMD through the SVD of X (Tu et al. 2014): the nonzero spectrum of K_s = Y X^+ (eqs. 5.9,
    6.18) and its exact eigenvectors Phi = Y V S^-1 W, for snapshots with fewer columns than rows.

    With m - 1 < n snapshot pairs, K_s has rank <= m - 1 and ``exact_dmd`` also returns n - m + 1 zero
    eigenvalues whose eigenvectors are arbitrary null vectors (random phases, possibly large
    amplitudes); here only the singular values above rtol x the largest are kept. The operator field
    is the reduced r x r matrix A~ = U* Y V S^-1.
    """
    x, y = snapshot_pairs(data)
    data = np.asarray(data, dtype=float)
    u, s, vh = np.linalg.svd(x, full_matrices=False)
    r = int(np.sum(s > rtol * s[0])) if s[0] > 0 else 0
    if r < 1:
        raise ValueError("the snapshots are all zero: no DMD mode")
    v_s = vh[:r].conj().T / s[None, :r]
    a_tilde = u[:, :r].conj().T @ y @ v_s
    eigenvalues, w = np.linalg.eig(a_tilde)
    modes = _unit_columns(y @ v_s @ w)
    return DMDResult(eigenvalues, modes, _amplitudes(modes, data[:, z0_index]), a_tilde)


def truncated_dmd(data: np.ndarray, rank: int, z0_index: int = 0, sort: bool = True) -> DMDResult:
    """Standard DMD with a rank-r SVD of X (eqs. 5.15-5.21).

    X = U S V* (5.15), A~ = U_t* Y V_t S_t^-1 (5.16), A~ Psi_r = Lambda Psi_r (5.17), Psi = U_t Psi_r
    (5.18); alpha_f = Psi^+ z_0 (5.21). With sort, modes are in descending |alpha_f| (§5.3.2).
    """
    x, y = snapshot_pairs(data)
    data = np.asarray(data, dtype=float)
    if not 1 <= rank <= min(x.shape):
        raise ValueError(f"rank must be in [1, {min(x.shape)}] for snapshots of shape {data.shape}, got {rank}")
    u, s, vh = np.linalg.svd(x, full_matrices=False)
    if s[rank - 1] <= s[0] * np.finfo(float).eps * max(x.shape):
        raise ValueError(f"rank {rank} exceeds the numerical rank of the snapshots (singular values {s[:rank]})")
    u_t, s_t, v_t = u[:, :rank], s[:rank], vh[:rank].conj().T
    a_tilde = u_t.conj().T @ y @ v_t / s_t[None, :]
    eigenvalues, psi_r = np.linalg.eig(a_tilde)
    modes = _unit_columns(u_t @ psi_r)
    amplitudes = _amplitudes(modes, data[:, z0_index])
    if sort:
        order = np.argsort(-np.abs(amplitudes), kind="stable")
        eigenvalues, modes, amplitudes = eigenvalues[order], modes[:, order], amplitudes[order]
    return DMDResult(eigenvalues, modes, amplitudes, a_tilde)


def sort_modes(result: DMDResult, phase_tol: float = 1e-9, missing: str = "nearest") -> SortedModes:
    """Label phi_1, phi_2, phi_3 as in §5.4.2.

    Conjugates with Im(lambda) < 0 are dropped; phi_1 is the zero-phase mode (|angle| <= phase_tol)
    of largest |alpha|, phi_2 the one with angle in (0, 0.6], phi_3 in (0.6, 1.2]. Where a band is
    empty, missing="nearest" takes the remaining eigenvalue whose angle is nearest to the band (so a
    window always has a feature vector; ``filled`` records it) and missing="raise" raises ValueError.
    """
    if missing not in ("nearest", "raise"):
        raise ValueError(f"missing must be 'nearest' or 'raise', got {missing!r}")
    lam = result.eigenvalues
    keep = np.flatnonzero(lam.imag >= -phase_tol * np.maximum(1.0, np.abs(lam)))
    angle = np.angle(lam[keep])
    mag = np.abs(result.amplitudes[keep])
    bands = ((-phase_tol, phase_tol), (PHASE_BANDS[0][0] + phase_tol, PHASE_BANDS[0][1]), PHASE_BANDS[1])
    chosen, filled = [], []
    for i, (lo, hi) in enumerate(bands):
        # The first band is closed on both sides (angle == 0), the others are (lo, hi].
        inside = (angle >= lo) & (angle <= hi) if i == 0 else (angle > lo) & (angle <= hi)
        inside[chosen] = False
        if inside.any():
            cand = np.flatnonzero(inside)
            chosen.append(int(cand[np.argmax(mag[cand])]))
            filled.append(False)
            continue
        if missing == "raise":
            raise ValueError(f"no DMD eigenvalue with phase in band {i + 1} ({lo:.3g}, {hi:.3g}] rad")
        distance = np.maximum(lo - angle, angle - hi).clip(min=0.0)
        distance[chosen] = np.inf
        if not np.isfinite(distance).any():
            raise ValueError("fewer than three distinct DMD modes to label")
        chosen.append(int(np.argmin(distance)))
        filled.append(True)
    index = keep[np.array(chosen)]
    return SortedModes(
        modes=result.modes[:, index],
        eigenvalues=lam[index],
        amplitudes=result.amplitudes[index],
        index=index,
        filled=np.array(filled),
    )


def feature_vector(modes: SortedModes) -> np.ndarray:
    """Z = [|phi_1| |phi_2| |phi_3| |lambda_1..3| angle(lambda_1..3)] (eq. 5.28), length 3n + 6."""
    return np.concatenate(
        [np.abs(modes.modes).T.ravel(), np.abs(modes.eigenvalues), np.angle(modes.eigenvalues)]
    ).astype(float)


def surface_features(window: np.ndarray) -> np.ndarray:
    """Z of eq. 5.28 for one window of surface pressures (n sensors, m times): exact DMD, §5.4.2 sort."""
    return feature_vector(sort_modes(exact_dmd(window)))


def mode_similarity(modes: np.ndarray, library: np.ndarray) -> np.ndarray:
    """beta_ik = |<phi_i, (Omega_k)_i>| (§5.4.3) for modes (n, 3) against a library (K, n, 3): (3, K).

    The magnitude of the Hermitian inner product of unit modes, so the arbitrary phase of an
    eigenvector drops out; 1 means identical shape.
    """
    modes = np.asarray(modes)
    library = np.asarray(library)
    if library.ndim != 3 or library.shape[1:] != modes.shape:
        raise ValueError(f"library must have shape (K, {modes.shape[0]}, {modes.shape[1]}), got {library.shape}")
    return np.abs(np.einsum("ni,kni->ik", modes.conj(), library))


def dominant_mode(result: DMDResult, dt: float, min_frequency: float = 0.0) -> DominantMode:
    """The mode of largest |alpha| among those oscillating faster than ``min_frequency`` [Hz], from a
    decomposition of snapshots ``dt`` [s] apart: where the window's energy sits in the spectrum.

    The zero-phase modes (the window's mean, eq. 5.10's real eigenvalues) never count, so over windows
    of different runs this follows the shedding mode of §5.3.2, not the offset; nor do the round-off
    eigenvalues of K's null space (|Λ| below 1e-6 of the largest), whose phase means nothing.
    """
    if not (dt > 0.0 and np.isfinite(dt)):
        raise ValueError(f"dt must be a positive time step [s], got {dt}")
    lam = result.eigenvalues
    freq = np.abs(np.angle(lam)) / (2.0 * np.pi * dt)
    live = (freq > min_frequency) & (np.abs(lam) > 1e-6 * np.abs(lam).max(initial=0.0))
    if not live.any():
        raise ValueError(f"no mode oscillates faster than {min_frequency} Hz in the decomposition")
    amp = np.where(live, np.abs(result.amplitudes), -1.0)
    i = int(np.argmax(amp))
    return DominantMode(float(freq[i]), float(np.log(np.abs(lam[i])) / dt), float(amp[i]), complex(lam[i]), i)


def operator_spectrum(window: np.ndarray) -> np.ndarray:
    """U_K of the SVD K_s = U_K S_K V_K* (eq. 5.29), singular values decreasing.

    Each column's sign is fixed so that its entry of largest magnitude is positive; the SVD is
    otherwise unique only to within a sign per column (§5.5).
    """
    x, y = snapshot_pairs(window)
    k = y @ np.linalg.pinv(x)
    u = np.linalg.svd(k)[0]
    pivot = u[np.argmax(np.abs(u), axis=0), np.arange(u.shape[1])]
    return u * np.where(pivot < 0.0, -1.0, 1.0)[None, :]
