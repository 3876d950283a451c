"""Per-point signal analyses of one integration: spectra, dominant frequencies, peak-to-peak
values and the 0–1 test, in the shapes the store keeps.

The spectra are taken over the first ``P = analysis.spectrum.periods`` analysed forcing
periods (a whole number of periods: the forcing harmonics fall on bins), on the fixed order
axis 0, 1/P, 2/P, ..., ``max_harmonic`` (multiples of the forcing frequency), so that every
point of a sweep has the same axis (the response waterfall, seed 003 Fig. 9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gearsweep.analysis.spectral import amplitude_spectrum, dominant_frequencies, peak_to_peak
from gearsweep.analysis.zero_one import zero_one_test

#: Poincaré samples the 0–1 test uses (the last ones, at most the analysed periods)
ZERO_ONE_SAMPLES = 2000
#: spread of Poincaré samples (relative to max(1, |x|)) under which a series is a fixed point
REGULAR_SPREAD = 1e-9


def spectrum_orders(periods: int, max_harmonic: float) -> np.ndarray:
    """(n_order,) the order axis of stored spectra: k / periods for k = 0 .. max_harmonic·P."""
    return np.arange(int(math.floor(max_harmonic * periods + 1e-9)) + 1) / periods


@dataclass
class SpectralSummary:
    """What :func:`spectral_summary` gives; shapes as in :class:`gearsweep.records.PointRecord`."""

    spectrum: np.ndarray
    peak_to_peak: np.ndarray
    dominant_order: np.ndarray
    dominant_amplitude: np.ndarray


def spectral_summary(
    series: np.ndarray,
    samples_per_period: int,
    periods: int,
    window: str,
    max_harmonic: float,
    peaks: int,
) -> SpectralSummary:
    """Spectra of the columns of ``series`` over their first ``periods`` forcing periods.

    Parameters
    ----------
    series : (n, n_spec) samples, ``samples_per_period`` per forcing period, from the start
        of a period on
    periods : P, forcing periods analysed; fewer available give NaN spectra (not a shorter
        window: the order axis is fixed)
    window, max_harmonic, peaks : ``analysis.spectrum`` settings

    Returns
    -------
    SpectralSummary with (n_spec, n_order) spectra on :func:`spectrum_orders`, orders above
    the Nyquist order (samples_per_period / 2) NaN
    """
    orders = spectrum_orders(periods, max_harmonic)
    n_spec = series.shape[1]
    spec = np.full((n_spec, orders.size), np.nan)
    p2p = np.full(n_spec, np.nan)
    dom_o = np.full((n_spec, peaks), np.nan)
    dom_a = np.full((n_spec, peaks), np.nan)
    n = periods * samples_per_period
    if series.shape[0] >= n and n >= 4:
        for i in range(n_spec):
            x = series[:n, i]
            if not np.all(np.isfinite(x)):
                continue
            # the mean is taken out before the window (its leakage would make a false peak
            # at order 1/P) and put back as the DC bin
            mean = float(np.mean(x))
            order, amp = amplitude_spectrum(x - mean, samples_per_period, window)
            amp[0] = abs(mean)
            m = min(orders.size, order.size)
            spec[i, :m] = amp[:m]
            p2p[i] = peak_to_peak(x)
            dom_o[i], dom_a[i] = dominant_frequencies(order[:m], amp[:m], peaks)
    return SpectralSummary(spec, p2p, dom_o, dom_a)


def zero_one_k(poincare: np.ndarray) -> float:
    """K of the 0–1 test on the first column of (n, n_obs) Poincaré samples (NaN if short)."""
    if poincare.shape[0] == 0 or poincare.shape[1] == 0:
        return float("nan")
    phi = poincare[-ZERO_ONE_SAMPLES:, 0]
    phi = phi[np.isfinite(phi)]
    # a fixed point up to the integrator's rounding or a decayed transient (the classifier's
    # own scale, 1e-9 of max(1, |x|)): regular, K = 0, not the correlation of noise
    if phi.size and np.ptp(phi) <= REGULAR_SPREAD * max(1.0, float(np.max(np.abs(phi)))):
        return 0.0
    return float(zero_one_test(phi))
