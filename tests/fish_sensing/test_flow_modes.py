"""Mode selection, phase normalization, features and projection of chapter 6 on synthetic modal data.

The data are built from known modes (a mean, a fundamental, its harmonic, a fast-decaying fitting
mode), so the right answer is known exactly.
"""

import numpy as np
import pytest

from fish_sensing import dmd
from fish_sensing.flow import modes as flow_modes


def synthetic(n=30, m=120, w=0.4, w3=0.8, decay=None, seed=0):
    """Real snapshots (n, m) = psi1 + 2 Re(psi2 e^{i w q}) + 2 Re(psi3 e^{i w3 q}) [+ a decaying mode]."""
    rng = np.random.default_rng(seed)
    q = np.arange(m)
    psi1 = rng.normal(size=n) + 3.0
    psi2 = rng.normal(size=n) + 1j * rng.normal(size=n)
    psi3 = 0.4 * (rng.normal(size=n) + 1j * rng.normal(size=n))
    data = (
        psi1[:, None] + 2 * (psi2[:, None] * np.exp(1j * w * q)).real + 2 * (psi3[:, None] * np.exp(1j * w3 * q)).real
    )
    if decay is not None:
        psi4 = 10.0 * (rng.normal(size=n) + 1j * rng.normal(size=n))
        data = data + 2 * (psi4[:, None] * (decay * np.exp(1j * 2.5)) ** q).real
    return data


def test_harmonic_rule_picks_mean_fundamental_and_harmonic():
    res = flow_modes.field_dmd(synthetic(), rank=5)
    ms = flow_modes.select(res, flow_modes.HarmonicRule())
    assert np.angle(ms.eigenvalues) == pytest.approx([0.0, 0.4, 0.8], abs=1e-6)
    assert not ms.filled.any()


def test_persistence_weighting_ignores_a_decaying_mode_with_large_amplitude():
    data = synthetic(decay=0.5)
    res = flow_modes.field_dmd(data, rank=7)
    plain = flow_modes.select(res, flow_modes.HarmonicRule())
    weighted = flow_modes.select(res, flow_modes.HarmonicRule(), window=data.shape[1] - 1)
    # by |alpha| alone the decaying mode at 2.5 rad wins the harmonic slot; weighted by persistence it does not
    assert np.min(np.abs(np.angle(plain.eigenvalues[1:]) - 2.5)) < 1e-3
    assert np.angle(weighted.eigenvalues) == pytest.approx([0.0, 0.4, 0.8], abs=1e-6)


def test_persistence_weighting_does_not_reward_a_growing_fitting_mode():
    # a mean, the fundamental at 0.4 rad and its harmonic on the unit circle, and a fitting mode of tiny
    # amplitude at 1.7 rad that grows by 1.5 per snapshot (what exact DMD of a noisy surface window returns)
    lam = np.array([1.0, np.exp(0.4j), np.exp(0.8j), 1.5 * np.exp(1.7j)])
    res = dmd.DMDResult(lam, np.eye(4, dtype=complex), np.array([4.0, 1.5, 0.3, 0.004]), np.eye(4))
    ms = flow_modes.select(res, flow_modes.HarmonicRule(ratio=1.9, ratio_max=2.1), window=60)
    assert np.angle(ms.eigenvalues) == pytest.approx([0.0, 0.4, 0.8], abs=1e-9)
    assert not ms.filled.any()


def test_a_mean_split_into_a_conjugate_pair_is_merged_back_into_the_zero_phase_mode():
    # exact DMD of float32 data now and then returns the window's mean as a pair of phase +-0.0012 rad;
    # the only exactly real mode is then a growing fitting mode of tiny amplitude (index 7)
    rng = np.random.default_rng(3)
    n = 12
    cols = rng.normal(size=(n, 3)) + 1j * rng.normal(size=(n, 3)) + 3.0
    cols /= np.linalg.norm(cols, axis=0)
    modes = np.concatenate([cols[:, :1], np.conj(cols[:, :1]), cols[:, 1:], np.conj(cols[:, 1:]), np.eye(n)[:, :1]], 1)
    lam = np.array([np.exp(0.0012j), np.exp(-0.0012j), np.exp(0.4j), np.exp(0.8j), np.exp(-0.4j), np.exp(-0.8j), 1.4])
    a0 = 2.0 * np.exp(0.3j)
    amps = np.array([a0, np.conj(a0), 1.5, 0.3, 1.5, 0.3, 0.05])
    mean = 2 * (cols[:, 0] * a0).real  # what the pair adds to every snapshot
    res = dmd.DMDResult(lam, modes, amps, np.eye(7))
    merged = flow_modes.merge_mean_pairs(res)
    np.testing.assert_allclose(merged.modes[:, 0] * merged.amplitudes[0], mean)
    assert merged.eigenvalues[0] == pytest.approx(1.0) and merged.amplitudes[1] == 0.0
    ms = flow_modes.select(res, flow_modes.HarmonicRule(ratio=1.9, ratio_max=2.1), window=60)
    assert list(ms.index) == [0, 2, 3] and not ms.filled.any()
    np.testing.assert_allclose((ms.modes[:, 0] * ms.amplitudes[0]).real, mean)
    # with a smaller tolerance the pair is an oscillation, and stays two modes
    assert flow_modes.merge_mean_pairs(res, tol=1e-4) is res


def test_band_rule_takes_the_dominant_mode_per_band_and_flags_empty_bands():
    res = flow_modes.field_dmd(synthetic(w=1.04, w3=2.08, decay=0.9), rank=7)
    rule = flow_modes.forced_rule(1.04, 1.0, (0.33, 0.43))
    ms = flow_modes.select(res, rule)
    assert ms.a == 4
    ang = np.angle(ms.eigenvalues)
    assert ang[0] == pytest.approx(0.0, abs=1e-9)
    assert ang[1] == pytest.approx(1.04, abs=1e-6) and ang[3] == pytest.approx(2.08, abs=1e-6)
    assert list(ms.filled) == [False, False, True, False]  # nothing near 0.38 rad: nearest taken, flagged


def test_recompute_band_spans_the_identified_phases_plus_margin():
    lo, hi = flow_modes.recompute_band([0.35, 0.36, 0.41, 0.38, None], margin=0.02, quantiles=(0.0, 1.0))
    assert (lo, hi) == pytest.approx((0.33, 0.43))
    with pytest.raises(ValueError, match="no phases"):
        flow_modes.recompute_band([None])


def test_phase_normalization_makes_reference_real_and_keeps_mode_times_amplitude():
    res = flow_modes.field_dmd(synthetic(), rank=5)
    ms = flow_modes.select(res, flow_modes.HarmonicRule())
    ref = np.array([3, 7, 11])
    nm = flow_modes.normalize_phase(ms, ref)
    r = nm.modes[ref, np.arange(3)]
    assert np.allclose(r.imag, 0.0, atol=1e-12) and np.all(r.real > 0)
    np.testing.assert_allclose(nm.modes * nm.amplitudes, ms.modes * ms.amplitudes, atol=1e-12)


def test_features_round_trip_and_length():
    res = flow_modes.field_dmd(synthetic(n=12), rank=5)
    ms = flow_modes.normalize_phase(flow_modes.select(res, flow_modes.HarmonicRule()), 0)
    x = flow_modes.feature_vector(ms)
    assert x.shape == (flow_modes.feature_length(12, 3),) == ((2 * 3 - 1) * 13,)
    modes, amps = flow_modes.unpack_features(x, 12, 3)
    np.testing.assert_allclose(modes[:, 1:], ms.modes[:, 1:], atol=1e-12)
    np.testing.assert_allclose(modes[:, 0], ms.modes[:, 0].real)
    np.testing.assert_allclose(amps[1:], ms.amplitudes[1:], atol=1e-12)
    with pytest.raises(ValueError, match="does not fit"):
        flow_modes.unpack_features(x[:-1], 12, 3)


def test_projection_of_the_true_modes_reproduces_three_mode_data():
    data = synthetic()
    ms = flow_modes.select(flow_modes.field_dmd(data, rank=5), flow_modes.HarmonicRule())
    rec = flow_modes.project(ms.modes, ms.eigenvalues, ms.amplitudes, np.arange(data.shape[1]))
    np.testing.assert_allclose(rec, data, atol=1e-8 * np.abs(data).max())
    # unit-circle eigenvalues change nothing for steady modes
    rec_u = flow_modes.project(ms.modes, ms.eigenvalues, ms.amplitudes, np.arange(50), unit=True)
    np.testing.assert_allclose(rec_u, data[:, :50], atol=1e-6 * np.abs(data).max())


def test_surface_dmd_of_a_short_window_keeps_the_nonzero_spectrum_only():
    # 80 surface points, 30 snapshots: K_s = Y X^+ has rank 29; the zero eigenvalues (arbitrary phases and
    # null-vector modes) are not returned, and the labelled modes are the true ones
    data = synthetic(n=80, m=30) + 1e-9 * np.random.default_rng(3).normal(size=(80, 30))
    res = flow_modes.surface_dmd(data)
    assert len(res.eigenvalues) == 5  # mean, two conjugate pairs; the 1e-9 noise is below the cut
    ms = flow_modes.select(res, flow_modes.HarmonicRule(), window=29)
    assert np.angle(ms.eigenvalues) == pytest.approx([0.0, 0.4, 0.8], abs=1e-6)
    rec = flow_modes.project(ms.modes, ms.eigenvalues, ms.amplitudes, np.arange(30))
    np.testing.assert_allclose(rec, data, atol=1e-6 * np.abs(data).max())
    # with at least as many snapshots as points it is the chapter's exact DMD (eq. 6.18)
    small = synthetic(n=6, m=40)
    np.testing.assert_allclose(flow_modes.surface_dmd(small).operator, dmd.exact_dmd(small).operator)


def test_the_second_harmonic_range_is_recomputed_from_the_ratios_found():
    res = flow_modes.field_dmd(synthetic(w=0.35, w3=0.7, decay=0.5), rank=7)
    assert flow_modes.harmonic_ratio(res, window=119) == pytest.approx(2.0, abs=1e-6)
    lo, hi = flow_modes.recompute_band([1.98, 2.0, 2.02, 2.01, None], 0.1, (0.0, 1.0), (1.1, np.inf))
    assert (lo, hi) == pytest.approx((1.88, 2.12))
    rule = flow_modes.HarmonicRule(ratio=lo, ratio_max=hi)
    assert np.angle(flow_modes.select(res, rule, 119).eigenvalues) == pytest.approx([0.0, 0.35, 0.7], abs=1e-6)
    assert flow_modes.recompute_band([1.12], 0.1, (0.0, 1.0), (1.1, np.inf))[0] == 1.1


def test_bad_inputs_are_refused_with_reasons():
    with pytest.raises(ValueError, match="phase bands"):
        flow_modes.BandRule(((1.2, 1.0),))
    with pytest.raises(ValueError, match="Nyquist"):
        flow_modes.forcing_bands(2.0, 1.0)
    with pytest.raises(ValueError, match="positive phase"):
        q = np.arange(20)
        real = np.outer(np.arange(1.0, 6.0), 0.9**q) + np.outer(np.ones(5) - np.arange(5) % 2, 0.7**q)
        flow_modes.select(flow_modes.field_dmd(real, 2), flow_modes.HarmonicRule())
    with pytest.raises(ValueError, match="surface samples"):
        flow_modes.surface_matrix(np.ones(5), 0.0, 1.0, 1.0)


def test_alignment_removes_the_window_start_from_phase_locked_amplitudes():
    field = synthetic(n=40, m=160)
    surface = field[::8]  # 5 "sensors" that see the same phase-locked modes
    rule = flow_modes.HarmonicRule()
    out = []
    for b in (0, 7, 23):
        w = flow_modes.window_modes(surface[:, b : b + 101], rule, field[:, b : b + 101], rank=5, s_ref=0, f_ref=0)
        ph = flow_modes.surface_phase(w.surface)
        assert ph[0] == 1.0 and np.allclose(np.abs(ph), 1.0)
        s, f = flow_modes.align(w.surface, ph), flow_modes.align(w.field, ph)
        assert np.allclose(s.amplitudes[1:].imag, 0.0, atol=1e-9) and np.all(s.amplitudes[1:].real > 0)
        np.testing.assert_allclose(flow_modes.unalign(f.amplitudes, ph), w.field.amplitudes)
        out.append((w.field.amplitudes, f.amplitudes))
    # the raw field amplitudes turn with b, the aligned ones do not
    assert abs(out[0][0][1] - out[1][0][1]) > 0.1 * abs(out[0][0][1])
    for _, aligned in out[1:]:
        np.testing.assert_allclose(aligned, out[0][1], rtol=1e-6, atol=1e-8)
