"""Spectral, wavelet and 0–1 views of a response (gearsweep.analysis.spectral, .wavelet,
.zero_one).

Expected values come from signals built here with known content: tones on and between DFT
bins, a linear chirp, the logistic map at r = 4 (chaotic), period-2, quasi-periodic and
constant series (regular). The FFT mean-square displacement of the 0–1 test is checked
against the literal double sum, and the whole test against a direct implementation of
Gottwald & Melbourne (2009).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearsweep.analysis import zero_one
from gearsweep.analysis.spectral import (
    WINDOWS,
    amplitude_spectrum,
    dominant_frequencies,
    harmonic_marks,
    peak_to_peak,
)
from gearsweep.analysis.wavelet import MORLET, cone_of_influence, ridge, scalogram
from gearsweep.analysis.zero_one import (
    ZERO_ONE_CHAOTIC,
    mean_square_displacement,
    zero_one_test,
    zero_one_verdict,
)

# --- spectral -----------------------------------------------------------------------------

N_SAMPLES = 1024
SAMPLES_PER_PERIOD = 32.0  # a record of 32 mesh periods: bin k is order k / 32


def _tone(bin_: float, amplitude: float, phase: float, n: int = N_SAMPLES) -> np.ndarray:
    return amplitude * np.cos(2 * np.pi * bin_ * np.arange(n) / n + phase)


def test_order_axis_is_bins_over_periods():
    order, amplitude = amplitude_spectrum(np.ones(10), 2.5, "rectangular")
    assert order.shape == amplitude.shape == (6,)
    np.testing.assert_allclose(order, np.arange(6) * 2.5 / 10, rtol=0, atol=1e-15)
    assert amplitude[0] == pytest.approx(1.0, rel=1e-15)
    np.testing.assert_allclose(amplitude[1:], 0.0, atol=1e-15)


@pytest.mark.parametrize("window", WINDOWS)
def test_tone_on_a_bin_reads_its_amplitude_exactly(window):
    order, amplitude = amplitude_spectrum(_tone(96, 1.7, 0.4), SAMPLES_PER_PERIOD, window)
    assert order[96] == 3.0
    assert amplitude[96] == pytest.approx(1.7, rel=1e-12)
    orders, amplitudes = dominant_frequencies(order, amplitude, count=1)
    assert orders[0] == 3.0
    assert amplitudes[0] == pytest.approx(1.7, rel=1e-12)


def test_nyquist_and_dc_bins_are_not_doubled():
    n = 64
    x = 0.25 + 0.6 * (-1.0) ** np.arange(n)  # a cosine at the Nyquist frequency, phase 0
    _, amplitude = amplitude_spectrum(x, 4.0, "rectangular")
    assert amplitude[0] == pytest.approx(0.25, rel=1e-12)
    assert amplitude[-1] == pytest.approx(0.6, rel=1e-12)


def test_flattop_reads_amplitudes_between_bins():
    # scipy's flat-top window loses at most 0.1125 % (half a bin); Hann loses 15 % there
    offsets = np.linspace(0.0, 0.5, 11)
    errors = []
    for offset in offsets:
        _, amplitude = amplitude_spectrum(_tone(100 + offset, 1.7, 0.4), 32.0, "flattop")
        errors.append(np.max(amplitude) / 1.7 - 1.0)
    assert np.max(np.abs(errors)) < 1.2e-3
    assert errors[-1] == pytest.approx(-1.12e-3, abs=0.02e-3)
    _, hann = amplitude_spectrum(_tone(100.5, 1.7, 0.4), 32.0, "hann")
    assert np.max(hann) / 1.7 - 1.0 == pytest.approx(-0.151, abs=0.002)


@pytest.mark.parametrize("window", WINDOWS)
def test_two_tones_and_a_mean(window):
    j = np.arange(N_SAMPLES)
    x = (
        0.7
        + 1.3 * np.cos(2 * np.pi * 1.0 * j / SAMPLES_PER_PERIOD)
        + 0.4 * np.cos(2 * np.pi * 2.5 * j / SAMPLES_PER_PERIOD + 1.0)
    )
    order, amplitude = amplitude_spectrum(x, SAMPLES_PER_PERIOD, window)
    assert amplitude[0] == pytest.approx(0.7, rel=1e-12)
    orders, amplitudes = dominant_frequencies(order, amplitude, count=2)
    np.testing.assert_array_equal(orders, [1.0, 2.5])
    np.testing.assert_allclose(amplitudes, [1.3, 0.4], rtol=0, atol=1e-9)


def test_a_large_mean_makes_no_low_order_peak():
    # the mean is removed before windowing: without that Hann puts half of it into bin 1
    x = 50.0 + _tone(64, 0.1, 0.0)
    order, amplitude = amplitude_spectrum(x, SAMPLES_PER_PERIOD, "hann")
    assert amplitude[0] == pytest.approx(50.0, rel=1e-12)
    assert amplitude[1] < 1e-12
    orders, _ = dominant_frequencies(order, amplitude, count=1)
    assert orders[0] == 2.0


def test_dominant_frequencies_peak_rule_and_padding():
    order = np.arange(8) * 0.5
    amplitude = np.array([9.0, 1.0, 3.0, 3.0, 2.0, 0.5, 4.0, 8.0])
    # bin 0 is DC, bins 2 and 3 tie (both peaks), bin 6 is not a peak (bin 7 is larger), bin
    # 7 is the last bin and never a peak
    orders, amplitudes = dominant_frequencies(order, amplitude, count=4)
    np.testing.assert_array_equal(orders[:2], [1.0, 1.5])
    np.testing.assert_array_equal(amplitudes[:2], [3.0, 3.0])
    assert np.all(np.isnan(orders[2:])) and np.all(np.isnan(amplitudes[2:]))
    flat_orders, _ = dominant_frequencies(order, np.full(8, 2.0), count=2)
    assert np.all(np.isnan(flat_orders))


def test_spectrum_rejects_bad_input():
    with pytest.raises(ValueError, match="unknown window 'hamming'"):
        amplitude_spectrum(np.ones(16), 4.0, "hamming")
    with pytest.raises(ValueError, match="at least 4"):
        amplitude_spectrum(np.ones(3), 4.0)
    x = np.ones(16)
    x[5] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        amplitude_spectrum(x, 4.0)
    with pytest.raises(ValueError, match="samples_per_period"):
        amplitude_spectrum(np.ones(16), 0.0)


def test_peak_to_peak():
    t = np.arange(256) / 64.0
    x = 2.5 * np.sin(2 * np.pi * t) + 4.0  # samples on the crests and the troughs
    assert peak_to_peak(x) == pytest.approx(5.0, rel=1e-12)
    x[[3, 7]] = [np.nan, np.inf]
    assert peak_to_peak(x) == pytest.approx(5.0, rel=1e-12)
    assert math.isnan(peak_to_peak(np.full(4, np.nan)))
    assert math.isnan(peak_to_peak(np.array([])))


def test_harmonic_marks_of_the_mesh_frequency():
    assert harmonic_marks(4.5) == [(1.0, "ω"), (2.0, "2ω"), (3.0, "3ω"), (4.0, "4ω")]
    assert harmonic_marks(3.0, labels=("ωh",)) == [(1.0, "ωh"), (2.0, "2ωh"), (3.0, "3ωh")]


def test_harmonic_marks_with_a_second_excitation():
    marks = harmonic_marks(2.0, ratios=(1.0, 0.3), labels=("ω", "ωF"))
    expected = [
        (0.3, "ωF"),
        (0.4, "ω−2ωF"),
        (0.6, "2ωF"),
        (0.7, "ω−ωF"),
        (0.9, "3ωF"),
        (1.0, "ω"),
        (1.2, "4ωF"),
        (1.3, "ω+ωF"),
        (1.4, "2ω−2ωF"),
        (1.5, "5ωF"),
        (1.6, "ω+2ωF"),
        (1.7, "2ω−ωF"),
        (1.8, "6ωF"),
        (2.0, "2ω"),
    ]
    assert [label for _, label in marks] == [label for _, label in expected]
    np.testing.assert_allclose([f for f, _ in marks], [f for f, _ in expected], atol=1e-12)


def test_harmonic_marks_negative_combinations_and_duplicates():
    # 2·0.8 − 1 = 0.6 is written with a positive value; 1 − 0.5 = 0.5 duplicates ωF
    marks = {label: f for f, label in harmonic_marks(1.2, (1.0, 0.8), ("ω", "ωF"))}
    assert marks["2ωF−ω"] == pytest.approx(0.6, abs=1e-12)
    assert "ω−2ωF" not in marks
    marks = harmonic_marks(1.0, (1.0, 0.5), ("ω", "ωF"))
    assert marks == [(0.5, "ωF"), (1.0, "ω")]
    frequencies = [f for f, _ in harmonic_marks(6.0, (1.0, 0.37, 0.61), max_combination=3)]
    assert frequencies == sorted(frequencies)
    assert np.min(np.diff(frequencies)) > 1e-9
    assert 0 < frequencies[0] and frequencies[-1] <= 6.0


# --- wavelet ------------------------------------------------------------------------------

DT = 1.0 / 64.0  # 64 samples per time unit
N_WAVELET = 4096


@pytest.mark.parametrize("frequency", [0.5, 2.0, 12.0])
def test_scalogram_reads_the_amplitude_of_a_sinusoid(frequency):
    # 12 cycles per time unit is 0.375 of the Nyquist frequency: without the correction for
    # the one-sample averaging of the discrete wavelet it would read 5.7 % low
    t = np.arange(N_WAVELET) * DT
    x = 5.0 + 1.7 * np.cos(2 * np.pi * frequency * t + 0.3)
    frequencies = np.array([frequency / 2, frequency, frequency * 2])
    amplitude, returned = scalogram(x, DT, frequencies)
    assert amplitude.shape == (3, N_WAVELET)
    np.testing.assert_array_equal(returned, frequencies)
    # at the edge of the cone the truncated wavelet still loses 8 %: read two cones away
    edge = np.count_nonzero(cone_of_influence(N_WAVELET, DT, frequencies)[1]) // 2
    index = np.arange(N_WAVELET)
    away = np.minimum(index, N_WAVELET - 1 - index) >= 2 * edge
    assert 0.8 < away.mean() < 1.0
    np.testing.assert_allclose(amplitude[1, away], 1.7, rtol=0.01)
    assert np.all(amplitude[[0, 2]][:, away] < 0.05 * 1.7)  # an octave off: little


def test_ridge_follows_a_linear_chirp():
    t = np.arange(N_WAVELET) * DT
    f0, rate = 1.0, 3.0 / 64.0  # 1 → 4 cycles per time unit over the record
    x = np.cos(2 * np.pi * (f0 * t + 0.5 * rate * t**2))
    frequencies = np.geomspace(0.25, 16.0, 181)
    amplitude, _ = scalogram(x, DT, frequencies)
    path = ridge(amplitude, frequencies)
    coi = cone_of_influence(N_WAVELET, DT, frequencies)
    rows = np.searchsorted(frequencies, path)
    outside = ~coi[rows, np.arange(N_WAVELET)]
    assert outside.mean() > 0.9
    error = np.abs(path / (f0 + rate * t) - 1.0)
    assert np.max(error[outside]) < 0.05
    assert np.max(error[~outside]) > 0.05  # the edges are where the ridge goes wrong


def test_ridge_ignores_nan_and_marks_empty_columns():
    amplitude = np.array([[1.0, np.nan, np.nan], [np.nan, 0.5, np.nan], [0.2, 0.1, np.nan]])
    path = ridge(amplitude, np.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(path[:2], [1.0, 2.0])
    assert math.isnan(path[2])


def test_cone_of_influence_is_the_e_folding_time():
    # cmor1.5-1.0 at 1 cycle per time unit: scale 1 time unit, e-folding time √1.5; with
    # dt = 0.1 the samples 0..12 (and their mirror images) are within 1.2247 of an edge
    coi = cone_of_influence(101, 0.1, np.array([1.0, 2.0]))
    assert coi.shape == (2, 101)
    expected = np.zeros(101, bool)
    expected[:13] = expected[-13:] = True
    np.testing.assert_array_equal(coi[0], expected)
    assert np.count_nonzero(coi[1]) == 2 * 7  # √1.5 / 2 = 0.612: samples 0..6
    # B = 2 is Torrence & Compo's Morlet and its √2 s: 14.14 samples at dt = 0.1
    tc = cone_of_influence(101, 0.1, np.array([1.0]), wavelet="cmor2.0-1.0")
    assert np.count_nonzero(tc[0]) == 2 * 15


def test_wavelet_rejects_bad_frequencies():
    x = np.zeros(256)
    with pytest.raises(ValueError, match="Nyquist"):
        scalogram(x, DT, np.array([1.0, 40.0]))
    with pytest.raises(ValueError, match="Nyquist"):
        scalogram(x, DT, np.array([1.0, 32.0]))
    with pytest.raises(ValueError, match="ascending"):
        scalogram(x, DT, np.array([2.0, 1.0]))
    with pytest.raises(ValueError, match="positive"):
        scalogram(x, DT, np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="complex Morlet"):
        scalogram(x, DT, np.array([1.0]), wavelet="mexh")
    assert MORLET == "cmor1.5-1.0"


# --- 0–1 test -----------------------------------------------------------------------------


def _logistic(n: int, r: float = 4.0, x0: float = 0.3, discard: int = 100) -> np.ndarray:
    x = x0
    out = np.empty(n + discard)
    for i in range(n + discard):
        x = r * x * (1.0 - x)
        out[i] = x
    return out[discard:]


def _quasi_periodic(n: int = 2000) -> np.ndarray:
    return np.sin(2 * np.pi * 0.5 * (math.sqrt(5.0) - 1.0) * np.arange(n))


def test_logistic_map_is_chaotic():
    k = zero_one_test(_logistic(2000))
    assert k > 0.9
    assert zero_one_verdict(k) is True


@pytest.mark.parametrize(
    "series",
    [
        np.tile([0.2, 0.8], 1000),  # period 2
        np.tile([0.1, 0.5, 0.9], 667),  # period 3
        _quasi_periodic(),
    ],
    ids=["period-2", "period-3", "quasi-periodic"],
)
def test_regular_series_are_not_chaotic(series):
    k = zero_one_test(series)
    assert abs(k) < 0.1
    assert zero_one_verdict(k) is False


def test_constant_series_is_a_fixed_point():
    assert zero_one_test(np.full(2000, 3.3)) == 0.0
    assert zero_one_test(np.full(2000, 3.3) + 1e-14 * np.sin(np.arange(2000))) == 0.0


@pytest.mark.parametrize(
    ("n", "n_cut", "fft_out"),
    [(300, 30, True), (370, 5, True), (300, 30, False)],
    ids=["even FFT length", "odd FFT length", "numpy<2 path"],
)
def test_msd_by_fft_equals_the_double_sum(n, n_cut, fft_out, monkeypatch):
    # FFT lengths 360 and 375: the mirror of the power spectrum with and without a Nyquist bin
    monkeypatch.setattr(zero_one, "_FFT_OUT", fft_out and zero_one._FFT_OUT)
    rng = np.random.default_rng(7)
    p = np.cumsum(rng.normal(size=(3, n)), axis=-1) + 4.0  # random walks off the origin
    q = np.cumsum(rng.normal(size=(3, n)), axis=-1) - 2.0
    fast = mean_square_displacement(p, q, n_cut)
    assert fast.shape == (3, n_cut)
    direct = np.empty((3, n_cut))
    for row in range(3):
        for lag in range(1, n_cut + 1):
            total = 0.0
            for j in range(n - lag):
                total += (p[row, j + lag] - p[row, j]) ** 2 + (q[row, j + lag] - q[row, j]) ** 2
            direct[row, lag - 1] = total / (n - lag)
    np.testing.assert_allclose(fast, direct, rtol=1e-10, atol=0)
    one = mean_square_displacement(p[1], q[1], n_cut)
    assert one.shape == (n_cut,)
    np.testing.assert_allclose(one, direct[1], rtol=1e-10, atol=0)
    # every lag up to N - 1 (no wrap-around of the circular correlation)
    full = mean_square_displacement(p[:1], q[:1], n - 1)[0]
    assert full[-1] == pytest.approx((p[0, -1] - p[0, 0]) ** 2 + (q[0, -1] - q[0, 0]) ** 2)


def _reference_k(phi: np.ndarray, n_c: int, seed: int) -> float:
    """Gottwald & Melbourne (2009) written out: p, q by cumulative sums of cos, sin; M by the
    double sum; V_osc with E φ; K_c by np.corrcoef; K the median."""
    n = phi.size
    n_cut = n // 10
    mean = phi.mean()
    j = np.arange(1, n + 1)
    lags = np.arange(1, n_cut + 1)
    ks = []
    for c in np.random.default_rng(seed).uniform(math.pi / 5, 4 * math.pi / 5, n_c):
        p = np.cumsum(phi * np.cos(j * c))
        q = np.cumsum(phi * np.sin(j * c))
        m = np.array(
            [np.mean((p[lag:] - p[:-lag]) ** 2 + (q[lag:] - q[:-lag]) ** 2) for lag in lags]
        )
        v_osc = mean**2 * (1 - np.cos(lags * c)) / (1 - np.cos(c))
        ks.append(np.corrcoef(lags, m - v_osc)[0, 1])
    return float(np.median(ks))


@pytest.mark.parametrize("kind", ["logistic", "quasi-periodic", "logistic r=3.5"])
def test_zero_one_matches_the_paper_written_out(kind):
    # the paper subtracts V_osc from M of the raw series; here the mean is removed from φ
    # instead: the same K up to terms that vanish with N
    phi = {
        "logistic": _logistic(600),
        "quasi-periodic": _quasi_periodic(600) + 0.5,
        "logistic r=3.5": _logistic(600, r=3.5),
    }[kind]
    k = zero_one_test(phi, n_c=9, seed=3)
    assert k == pytest.approx(_reference_k(phi, 9, 3), abs=0.005)
    centred = zero_one_test(phi - phi.mean(), n_c=9, seed=3)
    assert k == pytest.approx(_reference_k(phi - phi.mean(), 9, 3), abs=1e-9)
    assert centred == pytest.approx(k, abs=1e-12)


def test_zero_one_is_deterministic():
    phi = _logistic(2000)
    k0 = zero_one_test(phi, seed=0)
    assert zero_one_test(phi.copy(), seed=0) == k0
    k1 = zero_one_test(phi, seed=1)
    assert k1 != k0
    assert abs(k1 - k0) < 0.05


def test_zero_one_drops_nan_and_needs_enough_samples():
    phi = _logistic(2000)
    with_gaps = phi.copy()
    with_gaps[::50] = np.nan
    assert zero_one_test(with_gaps) > 0.9
    assert math.isnan(zero_one_test(phi[:99]))
    assert not math.isnan(zero_one_test(phi[:100]))
    short = np.full(150, np.nan)
    short[:90] = phi[:90]
    assert math.isnan(zero_one_test(short))
    assert math.isnan(zero_one_test(phi[:50], min_samples=60))
    with pytest.raises(ValueError, match="n_cut"):
        zero_one_test(phi, n_cut=2000)


def test_zero_one_verdict():
    assert ZERO_ONE_CHAOTIC == 0.5
    verdict = zero_one_verdict(np.array([0.9, 0.2, np.nan, 0.5, 0.51]))
    np.testing.assert_array_equal(verdict, [True, False, False, False, True])
    assert zero_one_verdict(np.nan) is False
    assert zero_one_verdict(0.97) is True
