"""Continuous Morlet wavelet scalograms of a transient or drifting response.

A scalogram shows how the frequency content of a response evolves in time (a run-up through a
resonance, the onset of a subharmonic, intermittent chaos), where an amplitude spectrum
(:mod:`gearsweep.analysis.spectral`) averages over the whole record. The transform is
PyWavelets' continuous wavelet transform (:func:`pywt.cwt`) with a complex Morlet wavelet
``"cmorB-C"``,

    ψ(t) = (π B)^(-1/2) exp(-t²/B) exp(2πi C t),

whose Fourier transform peaks at 1 at the frequency ``C / s`` of a scale ``s`` (Torrence &
Compo 1998, "A practical guide to wavelet analysis", Bull. Amer. Meteor. Soc. 79(1) 61-78).

Normalisation. PyWavelets scales the coefficients by ``sqrt(s)`` (``s`` the scale in samples)
and builds the discrete wavelet by differencing the integrated wavelet, which averages ψ over
one sample: its response to ``exp(iωn)`` at the centre frequency is
``sqrt(s) · sinc(ω/2)``, ``sinc(u) = sin(u)/u``, ω = 2π f dt in radians per sample. A real
sinusoid ``A cos(ωn + φ)`` puts half its amplitude at +ω, so

    amplitude = 2 |W(s, n)| / (sqrt(s) · sinc(ω/2))

reads ``A`` on the ridge of a stationary sinusoid away from the edges (to < 0.1 % below half
the Nyquist frequency; near the Nyquist frequency the image at −ω interferes).

Edges. Within the e-folding time of the wavelet from either end of the record the transform
sees the zero padding; :func:`cone_of_influence` marks that region (Torrence & Compo 1998,
§3g and table 1).
"""

from __future__ import annotations

import numpy as np
import pywt

__all__ = ["MORLET", "cone_of_influence", "ridge", "scalogram"]

MORLET = "cmor1.5-1.0"  # complex Morlet: bandwidth B = 1.5, centre frequency C = 1.0
#: log2 of the samples of the wavelet PyWavelets integrates (its default, 12, leaks ~5e-3)
WAVELET_PRECISION = 14


def _complex_morlet(wavelet: str) -> pywt.ContinuousWavelet:
    w = pywt.ContinuousWavelet(wavelet)
    if w.short_family_name != "cmor":
        raise ValueError(
            f"wavelet {wavelet!r} is not a complex Morlet 'cmorB-C': the amplitude "
            "normalisation and the cone of influence hold for complex Morlet wavelets only"
        )
    return w


def _frequencies(frequencies: np.ndarray, dt: float) -> np.ndarray:
    f = np.asarray(frequencies, dtype=float)
    if f.ndim != 1 or f.size == 0:
        raise ValueError(f"frequencies must be a non-empty 1-D array, got shape {f.shape}")
    if not np.all(np.isfinite(f)) or np.any(f <= 0.0):
        raise ValueError("frequencies must be positive and finite")
    if np.any(np.diff(f) <= 0.0):
        raise ValueError("frequencies must be strictly ascending")
    nyquist = 0.5 / dt
    if f[-1] >= nyquist:
        raise ValueError(
            f"frequency {f[-1]:g} is not below the Nyquist frequency 0.5/dt = {nyquist:g}"
        )
    return f


def _time_step(dt: float) -> float:
    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive number, got {dt}")
    return dt


def scalogram(
    x: np.ndarray, dt: float, frequencies: np.ndarray, wavelet: str = MORLET
) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude scalogram of a uniformly sampled response (complex Morlet CWT).

    Parameters
    ----------
    x : (n,) float
        Response samples (any unit), all finite; the mean is removed before the transform.
    dt : float
        Sampling interval, in time units (> 0).
    frequencies : (n_freq,) float
        Frequencies analysed, in cycles per time unit: positive, strictly ascending and below
        the Nyquist frequency ``0.5 / dt``.
    wavelet : str
        A complex Morlet wavelet name ``"cmorB-C"`` of PyWavelets (default :data:`MORLET`).

    Returns
    -------
    amplitude : (n_freq, n) float
        Normalised modulus of the transform, in the unit of ``x``: a stationary sinusoid of
        amplitude A reads ≈ A on its ridge away from the cone of influence.
    frequencies : (n_freq,) float
        The frequencies analysed (a copy of the input).

    Raises
    ------
    ValueError
        Non-finite or non-1-D ``x``, a bad ``dt``, frequencies not ascending, not positive or
        not below the Nyquist frequency, or a wavelet that is not a complex Morlet.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"x must be a 1-D array of at least 2 samples, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x has non-finite (NaN or inf) samples")
    dt = _time_step(dt)
    f = _frequencies(frequencies, dt)
    _complex_morlet(wavelet)
    scales = pywt.frequency2scale(wavelet, f * dt)  # in samples
    # precision 14 (2^14 samples of the wavelet's integral): PyWavelets' default 12 leaks
    # about 5e-3 of the peak into other frequencies (false bands in the scalogram)
    coefficients, _ = pywt.cwt(
        x - np.mean(x),
        scales,
        wavelet,
        sampling_period=dt,
        method="fft",
        precision=WAVELET_PRECISION,
    )
    half_omega = np.pi * f * dt  # ω/2, radians per sample
    gain = np.sqrt(scales) * np.sin(half_omega) / half_omega
    amplitude = np.abs(coefficients) * (2.0 / gain)[:, None]
    return amplitude, f.copy()


def ridge(amplitude: np.ndarray, frequencies: np.ndarray) -> np.ndarray:
    """Frequency of the largest scalogram amplitude at each time.

    Parameters
    ----------
    amplitude : (n_freq, n) float
        Scalogram from :func:`scalogram`; NaN entries are ignored.
    frequencies : (n_freq,) float
        Frequency of each row, in cycles per time unit.

    Returns
    -------
    (n,) float
        Ridge frequency at each time index, in the unit of ``frequencies``; NaN where a
        column has no finite amplitude.
    """
    amplitude = np.asarray(amplitude, dtype=float)
    f = np.asarray(frequencies, dtype=float)
    if amplitude.ndim != 2 or f.shape != (amplitude.shape[0],):
        raise ValueError(
            f"amplitude must be (n_freq, n) with n_freq = len(frequencies), got "
            f"{amplitude.shape} and {f.shape}"
        )
    finite = np.isfinite(amplitude)
    filled = np.where(finite, amplitude, -np.inf)
    out = f[np.argmax(filled, axis=0)]
    return np.where(np.any(finite, axis=0), out, np.nan)


def cone_of_influence(
    n: int, dt: float, frequencies: np.ndarray, wavelet: str = MORLET
) -> np.ndarray:
    """Where edge effects matter in a scalogram of ``n`` samples (to grey out in figures).

    Torrence & Compo (1998, §3g) take the e-folding time of the wavelet power of a spike at
    an edge: ``√2 s`` for their Morlet ``exp(-η²/2)``. The complex Morlet ``"cmorB-C"`` has the
    Gaussian ``exp(-t²/(B s²))``, whose power falls by e² at ``t = √B s``; ``B = 2`` is Torrence
    & Compo's wavelet and its ``√2 s``. With ``s = C / f`` the scale in time units, a point at
    time ``t`` is inside the cone where ``t < √B s`` or ``T - t < √B s``, ``T = (n - 1) dt``.

    Parameters
    ----------
    n : int
        Number of samples of the record (>= 1).
    dt : float
        Sampling interval, in time units (> 0).
    frequencies : (n_freq,) float
        Frequencies of the scalogram rows, in cycles per time unit (as for :func:`scalogram`).
    wavelet : str
        Complex Morlet wavelet name ``"cmorB-C"`` (default :data:`MORLET`).

    Returns
    -------
    (n_freq, n) bool
        True where the scalogram is affected by the edges.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n}")
    n = int(n)
    dt = _time_step(dt)
    f = _frequencies(frequencies, dt)
    w = _complex_morlet(wavelet)
    e_folding = np.sqrt(w.bandwidth_frequency) * w.center_frequency / f  # time units
    index = np.arange(n)
    to_edge = np.minimum(index, n - 1 - index) * dt
    return to_edge[None, :] < e_folding[:, None]
