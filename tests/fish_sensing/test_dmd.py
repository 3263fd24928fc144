"""fish_sensing.dmd: known linear systems with exact eigenvalues, PyDMD agreement, §5.4.2 sorting."""

import numpy as np
import pytest

from fish_sensing import dmd


def linear_system(eigenvalues, n, m, seed=0):
    """Snapshots (n, m) of z_{k+1} = A z_k with A real, of the given eigenvalues (conjugates included)."""
    rng = np.random.default_rng(seed)
    lam = np.asarray(eigenvalues, dtype=complex)
    assert len(lam) == n
    # Real block-diagonal form, then a random similarity: A is real with exactly these eigenvalues.
    blocks = np.zeros((n, n))
    i = 0
    for value in lam:
        if value.imag > 0:
            r, w = value.real, value.imag
            blocks[i : i + 2, i : i + 2] = [[r, -w], [w, r]]
            i += 2
        elif value.imag == 0:
            blocks[i, i] = value.real
            i += 1
    assert i == n
    s = rng.normal(size=(n, n))
    a = s @ blocks @ np.linalg.inv(s)
    z = np.empty((n, m))
    z[:, 0] = rng.normal(size=n)
    for k in range(1, m):
        z[:, k] = a @ z[:, k - 1]
    return a, z


def match(found, expected):
    """Greatest distance from each expected eigenvalue to the nearest found one."""
    found = np.asarray(found)
    return max(np.min(np.abs(found - e)) for e in expected)


EIGS = [1.0, 0.99 * np.exp(0.45j), 0.99 * np.exp(-0.45j), 0.97 * np.exp(0.9j), 0.97 * np.exp(-0.9j), 0.8]


def test_exact_dmd_recovers_operator_and_eigenvalues_of_a_linear_system():
    a, z = linear_system(EIGS, 6, 80)
    res = dmd.exact_dmd(z)
    assert match(res.eigenvalues, EIGS) < 1e-9
    np.testing.assert_allclose(res.operator, a, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(res.modes, axis=0), 1.0)
    # K Phi = Phi Lambda (eq. 5.10) and eq. 5.13 reconstructs every snapshot.
    np.testing.assert_allclose(res.operator @ res.modes, res.modes * res.eigenvalues, atol=1e-9)
    np.testing.assert_allclose(res.reconstruct(np.arange(80)), z, atol=1e-7)
    np.testing.assert_allclose(res.reconstruct(5), z[:, 5], atol=1e-9)


def test_amplitudes_refer_to_the_chosen_initial_snapshot():
    _, z = linear_system(EIGS, 6, 40, seed=3)
    res = dmd.exact_dmd(z, z0_index=10)
    np.testing.assert_allclose(res.reconstruct(0), z[:, 10], atol=1e-9)
    np.testing.assert_allclose(res.reconstruct(7), z[:, 17], atol=1e-8)


def test_truncated_dmd_of_low_rank_field_data():
    # A 300-point "field" driven by four latent linear states: rank 4 recovers the eigenvalues.
    rng = np.random.default_rng(1)
    lam = [0.995 * np.exp(0.3j), 0.995 * np.exp(-0.3j), 0.98 * np.exp(1.1j), 0.98 * np.exp(-1.1j)]
    _, latent = linear_system(lam, 4, 120, seed=2)
    field = rng.normal(size=(300, 4)) @ latent
    res = dmd.truncated_dmd(field, rank=4)
    assert res.operator.shape == (4, 4) and res.modes.shape == (300, 4)
    assert match(res.eigenvalues, lam) < 1e-9
    assert np.all(np.diff(np.abs(res.amplitudes)) <= 1e-12)  # descending |alpha_f| (§5.3.2)
    np.testing.assert_allclose(res.reconstruct(np.arange(120)), field, atol=1e-6 * np.abs(field).max())
    with pytest.raises(ValueError, match="numerical rank"):
        dmd.truncated_dmd(field, rank=6)
    with pytest.raises(ValueError, match="rank must be in"):
        dmd.truncated_dmd(field, rank=0)


def noisy_oscillation(n=10, m=150, seed=4):
    """Sensor-like data: a mean, two harmonics with travelling phase along the sensors, noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(m)
    phase = np.linspace(0, 2, n)[:, None]
    z = (
        3.0
        + np.linspace(1, 2, n)[:, None]
        + 2.0 * np.sin(0.45 * t[None, :] + phase)
        + 0.7 * np.cos(0.9 * t[None, :] + 2 * phase)
    )
    return z + 0.002 * rng.normal(size=z.shape)


def paired(ours_eigs, ours_modes, ours_amp, their_eigs, their_modes, their_amp):
    """Match modes by eigenvalue and compare shape (up to phase) and the product mode * amplitude."""
    for i, lam in enumerate(ours_eigs):
        j = int(np.argmin(np.abs(their_eigs - lam)))
        assert abs(their_eigs[j] - lam) < 1e-8
        mine = ours_modes[:, i]
        theirs = their_modes[:, j] / np.linalg.norm(their_modes[:, j])
        assert abs(np.vdot(theirs, mine)) == pytest.approx(1.0, abs=1e-8)
        np.testing.assert_allclose(mine * ours_amp[i], their_modes[:, j] * their_amp[j], atol=1e-7)


def test_exact_dmd_agrees_with_pydmd():
    pydmd = pytest.importorskip("pydmd")
    z = noisy_oscillation()
    ours = dmd.exact_dmd(z)
    ref = pydmd.DMD(svd_rank=z.shape[0], exact=True).fit(z)
    assert len(ref.eigs) == len(ours.eigenvalues) == 10
    paired(ours.eigenvalues, ours.modes, ours.amplitudes, ref.eigs, ref.modes, ref.amplitudes)


@pytest.mark.filterwarnings("ignore:Input data condition number")
def test_truncated_dmd_agrees_with_pydmd():
    pydmd = pytest.importorskip("pydmd")
    rng = np.random.default_rng(5)
    field = rng.normal(size=(400, 10)) @ noisy_oscillation()
    ours = dmd.truncated_dmd(field, rank=5)
    ref = pydmd.DMD(svd_rank=5, exact=False).fit(field)
    paired(ours.eigenvalues, ours.modes, ours.amplitudes, ref.eigs, ref.modes, ref.amplitudes)


def fake_result(eigenvalues, amplitudes, n=4):
    lam = np.asarray(eigenvalues, dtype=complex)
    modes = np.eye(n, len(lam), dtype=complex) + 0.1
    return dmd.DMDResult(lam, modes / np.linalg.norm(modes, axis=0), np.asarray(amplitudes, complex), np.eye(n))


def test_sort_modes_labels_by_phase_band_and_amplitude():
    lam = [np.exp(0.3j), np.exp(-0.3j), 1.0, 0.5, np.exp(0.5j), np.exp(1.0j), np.exp(-1.0j), -0.9]
    amp = [2.0, 2.0, 5.0, 7.0, 3.0, 1.0, 9.0, 50.0]
    s = dmd.sort_modes(fake_result(lam, amp, n=8))
    # zero phase: 1.0 and 0.5 are both real positive; 0.5 has the larger |alpha|.
    # (0, 0.6]: 0.3 rad (|a|=2) and 0.5 rad (|a|=3) -> 0.5 rad; (0.6, 1.2]: only exp(1.0j) (its
    # conjugate, with |a|=9, is dropped); -0.9 has phase pi and is never chosen.
    assert list(s.index) == [3, 4, 5]
    assert not s.filled.any()
    np.testing.assert_allclose(s.eigenvalues, [0.5, np.exp(0.5j), np.exp(1.0j)])
    np.testing.assert_allclose(np.abs(s.amplitudes), [7.0, 3.0, 1.0])


def test_sort_modes_with_an_empty_band():
    lam = [1.0, np.exp(0.4j), np.exp(-0.4j), np.exp(1.5j), np.exp(-1.5j)]
    res = fake_result(lam, [1, 1, 1, 1, 1], n=5)
    with pytest.raises(ValueError, match="band 3"):
        dmd.sort_modes(res, missing="raise")
    s = dmd.sort_modes(res)
    assert list(s.index) == [0, 1, 3] and list(s.filled) == [False, False, True]
    with pytest.raises(ValueError, match="missing"):
        dmd.sort_modes(res, missing="zero")


def test_feature_vector_of_ten_sensors_has_36_entries():
    z = noisy_oscillation()
    s = dmd.sort_modes(dmd.exact_dmd(z))
    f = dmd.feature_vector(s)
    assert f.shape == (36,) and f.dtype == float
    np.testing.assert_allclose(f[:10], np.abs(s.modes[:, 0]))
    np.testing.assert_allclose(f[30:33], np.abs(s.eigenvalues))
    # The data oscillate at 0.45 and 0.9 rad per sample: the labelled phases find them.
    np.testing.assert_allclose(f[33:], [0.0, 0.45, 0.9], atol=0.01)
    np.testing.assert_allclose(dmd.surface_features(z), f)


def test_the_feature_vector_is_blind_to_the_scale_of_the_window():
    # Unit-norm modes and no amplitudes: c * P and P give one Z, while the scale of the
    # fluctuation against the mean (a change of the data's shape) does change it.
    z = noisy_oscillation() + 3.0
    f = dmd.surface_features(z)
    for c in (1e-3, 0.5, 7.0, 2e4):
        np.testing.assert_allclose(dmd.surface_features(c * z), f, atol=1e-9)
    mean = z.mean(axis=1, keepdims=True)
    assert np.abs(dmd.surface_features(mean + 3.0 * (z - mean)) - f).max() > 1e-3


def test_bad_snapshots_are_refused_with_a_reason():
    with pytest.raises(ValueError, match="2-D"):
        dmd.exact_dmd(np.ones(5))
    with pytest.raises(ValueError, match="at least 2 snapshots"):
        dmd.exact_dmd(np.ones((3, 1)))
    bad = noisy_oscillation()
    bad[2, 7] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        dmd.exact_dmd(bad)


def test_mode_similarity_ignores_eigenvector_phase():
    rng = np.random.default_rng(0)
    modes = rng.normal(size=(10, 3)) + 1j * rng.normal(size=(10, 3))
    modes /= np.linalg.norm(modes, axis=0)
    other = rng.normal(size=(10, 3)) + 1j * rng.normal(size=(10, 3))
    other /= np.linalg.norm(other, axis=0)
    library = np.stack([modes * np.exp(1j * np.array([0.3, 2.0, -1.0])), other])
    beta = dmd.mode_similarity(modes, library)
    assert beta.shape == (3, 2)
    np.testing.assert_allclose(beta[:, 0], 1.0)
    assert np.all(beta[:, 1] < 0.99)
    with pytest.raises(ValueError, match="library must have shape"):
        dmd.mode_similarity(modes, library[:, :5])


def test_operator_spectrum_is_orthonormal_with_fixed_signs():
    z = noisy_oscillation()
    u = dmd.operator_spectrum(z)
    np.testing.assert_allclose(u.T @ u, np.eye(10), atol=1e-10)
    pivots = u[np.argmax(np.abs(u), axis=0), np.arange(10)]
    assert np.all(pivots > 0)
    # Same window, same image: the sign convention makes the spectrum a function of the data.
    np.testing.assert_allclose(dmd.operator_spectrum(z.copy()), u)


def _decaying_waves(dt=1 / 40, samples=150, sensors=10):
    """A mean offset, a strong 2 Hz wave decaying at 0.3 /s and a weaker 5 Hz wave, on 10 sensors."""
    t = np.arange(samples) * dt
    rng = np.random.default_rng(3)
    shape = rng.normal(size=(sensors, 5))
    strong = np.exp(-0.3 * t) * np.cos(2 * np.pi * 2.0 * t), np.exp(-0.3 * t) * np.sin(2 * np.pi * 2.0 * t)
    weak = 0.2 * np.cos(2 * np.pi * 5.0 * t), 0.2 * np.sin(2 * np.pi * 5.0 * t)
    return 10.0 * shape[:, :1] + shape[:, 1:] @ np.stack([*strong, *weak])


def test_dominant_mode_is_the_strongest_wave_not_the_mean():
    dt = 1 / 40
    mode = dmd.dominant_mode(dmd.exact_dmd(_decaying_waves(dt)), dt)
    assert mode.frequency == pytest.approx(2.0, rel=1e-6)
    assert mode.growth_rate == pytest.approx(-0.3, abs=1e-6)
    # above 3 Hz only the weak wave is left
    weak = dmd.dominant_mode(dmd.exact_dmd(_decaying_waves(dt)), dt, min_frequency=3.0)
    assert weak.frequency == pytest.approx(5.0, rel=1e-6) and weak.amplitude < mode.amplitude
    assert weak.growth_rate == pytest.approx(0.0, abs=1e-6)


def test_dominant_mode_refuses_what_has_no_wave():
    steady = np.outer(np.arange(1.0, 11.0), np.ones(50))
    with pytest.raises(ValueError, match="no mode oscillates"):
        dmd.dominant_mode(dmd.exact_dmd(steady), 0.025)
    with pytest.raises(ValueError, match="dt must be"):
        dmd.dominant_mode(dmd.exact_dmd(_decaying_waves()), 0.0)
