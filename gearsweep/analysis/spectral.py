"""Amplitude spectra of a steady-state response, with the frequency axis in mesh orders.

The response of a gear pair driven at the mesh frequency ωh is read in *orders*: multiples of
ωh, so that the mesh harmonics sit at 1, 2, 3, ... and a second excitation of ratio ωF/ωh (a
force or an eccentricity) at ωF/ωh and its combinations with the mesh harmonics
(:func:`harmonic_marks`). The signal is sampled uniformly, ``samples_per_period`` samples per
mesh period; a record of ``n`` samples spans ``n / samples_per_period`` mesh periods, so bin
``k`` of the one-sided DFT is order ``k / (n / samples_per_period)``.

Amplitudes are scaled by the coherent gain of the window (the sum of its samples), so that a
tone ``A cos(2π f t + φ)`` whose frequency falls on a bin reads exactly ``A`` in that bin for
every window (Harris 1978, "On the use of windows for harmonic analysis with the discrete
Fourier transform", Proc. IEEE 66(1) 51-83). Between bins the reading drops (scalloping): at
half a bin by 36 % with no window ("rectangular"), 15 % with Hann, 12 % with Blackman and
0.11 % with the flat-top window (scipy's, the five-term window of MATLAB's flattopwin), which
is the one to read amplitudes of tones that are not on a bin. The mean is removed before
windowing and reported as the DC bin.

Pure numpy (``scipy.signal.get_window`` only builds the windows).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "WINDOWS",
    "amplitude_spectrum",
    "dominant_frequencies",
    "harmonic_marks",
    "peak_to_peak",
]

WINDOWS = ("hann", "rectangular", "blackman", "flattop")

_MIN_SAMPLES = 4
_SAME_FREQUENCY = 1e-9  # orders; two marks closer than this are one mark
_MINUS = "\u2212"  # the minus sign of the labels, "2ω−ωF"


def _window(name: str, n: int) -> np.ndarray:
    if name not in WINDOWS:
        raise ValueError(f"unknown window {name!r}: expected one of {', '.join(WINDOWS)}")
    if name == "rectangular":
        return np.ones(n)
    # periodic (DFT-even) windows: an on-bin tone falls exactly on a bin of the window's kernel
    from scipy import signal  # imported here: scipy.signal takes a second to import

    return signal.get_window(name, n, fftbins=True)


def amplitude_spectrum(
    x: np.ndarray, samples_per_period: float, window: str = "hann"
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of a uniformly sampled response, in mesh orders.

    Parameters
    ----------
    x : (n,) float
        Response samples (any unit), uniformly spaced in time, all finite, n >= 4.
    samples_per_period : float
        Samples per mesh (forcing) period, > 0; need not be an integer.
    window : str
        One of :data:`WINDOWS`. "rectangular" applies no window; the others are the periodic
        (``fftbins=True``) windows of :func:`scipy.signal.get_window`.

    Returns
    -------
    order : (n // 2 + 1,) float
        Frequency of each bin in multiples of the mesh frequency,
        ``k / (n / samples_per_period)``.
    amplitude : (n // 2 + 1,) float
        Amplitude in the unit of ``x``: ``2 |X_k| / sum(w)``, with ``X = rfft(w (x - mean))``;
        the DC bin is ``|mean(x)|`` and, for even ``n``, the Nyquist bin is not doubled.
        A tone ``A cos(2π f t + φ)`` on a bin reads exactly ``A`` in that bin (away from DC
        and Nyquist by more than the half-width of the window's main lobe: any bin for
        "rectangular", 2 bins for "hann", 3 for "blackman", 5 for "flattop").

    Raises
    ------
    ValueError
        ``x`` not one-dimensional, with a non-finite sample or fewer than 4 samples; an unknown
        window; ``samples_per_period`` not a positive finite number.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"x must be one-dimensional, got shape {x.shape}")
    n_bad = int(np.count_nonzero(~np.isfinite(x)))
    if n_bad:
        raise ValueError(
            f"x has {n_bad} non-finite (NaN or inf) samples of {x.size}: "
            "a spectrum needs a complete, uniformly sampled record"
        )
    if x.size < _MIN_SAMPLES:
        raise ValueError(f"a spectrum needs at least {_MIN_SAMPLES} finite samples, got {x.size}")
    spp = float(samples_per_period)
    if not (np.isfinite(spp) and spp > 0.0):
        raise ValueError(f"samples_per_period must be a positive number, got {samples_per_period}")
    n = x.size
    w = _window(window, n)
    coherent_gain = float(np.sum(w))
    mean = float(np.mean(x))
    # the mean (the static deflection, often much larger than the oscillation) is removed
    # before windowing so that its leakage into the first bins makes no low-order peaks
    amplitude = np.abs(np.fft.rfft(w * (x - mean))) * (2.0 / coherent_gain)
    amplitude[0] = abs(mean)
    if n % 2 == 0:
        amplitude[-1] *= 0.5
    order = np.arange(amplitude.size) * (spp / n)
    return order, amplitude


def dominant_frequencies(
    order: np.ndarray, amplitude: np.ndarray, count: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` largest spectral peaks, DC excluded, largest first.

    A peak is an interior bin ``i`` (0 < i < len - 1) with ``amplitude[i]`` >= both neighbours
    and strictly greater than at least one (the DC bin is a neighbour of bin 1 but never a
    peak itself; the last bin has one neighbour and is not considered). Equal amplitudes keep
    the lower order first.

    Parameters
    ----------
    order : (m,) float
        Bin frequencies, in mesh orders (from :func:`amplitude_spectrum`).
    amplitude : (m,) float
        Amplitude of each bin; NaN bins are never peaks.
    count : int
        Number of peaks wanted, >= 1.

    Returns
    -------
    orders : (count,) float
        Orders of the peaks, largest amplitude first; NaN where fewer peaks exist.
    amplitudes : (count,) float
        Their amplitudes; NaN-padded likewise.
    """
    order = np.asarray(order, dtype=float)
    amplitude = np.asarray(amplitude, dtype=float)
    if order.ndim != 1 or order.shape != amplitude.shape:
        raise ValueError(
            f"order and amplitude must be 1-D of one length, got {order.shape} and "
            f"{amplitude.shape}"
        )
    if int(count) != count or count < 1:
        raise ValueError(f"count must be a positive integer, got {count}")
    count = int(count)
    out_order = np.full(count, np.nan)
    out_amplitude = np.full(count, np.nan)
    if amplitude.size < 3:
        return out_order, out_amplitude
    mid, left, right = amplitude[1:-1], amplitude[:-2], amplitude[2:]
    is_peak = (mid >= left) & (mid >= right) & ((mid > left) | (mid > right))
    peaks = np.flatnonzero(is_peak) + 1
    peaks = peaks[np.argsort(-amplitude[peaks], kind="stable")][:count]
    out_order[: peaks.size] = order[peaks]
    out_amplitude[: peaks.size] = amplitude[peaks]
    return out_order, out_amplitude


def peak_to_peak(x: np.ndarray) -> float:
    """Peak-to-peak value ``max - min`` over the finite samples of ``x`` (any shape).

    Returns NaN when ``x`` has no finite sample.
    """
    x = np.asarray(x, dtype=float)
    finite = x[np.isfinite(x)]
    if finite.size == 0:
        return float("nan")
    return float(np.max(finite) - np.min(finite))


def _term(coefficient: int, label: str) -> str:
    return label if coefficient == 1 else f"{coefficient}{label}"


def _combination_label(a: int, label_a: str, b: int, label_b: str) -> str:
    """Label of ``a·ra + b·rb`` with ``a > 0`` and ``b != 0``, written for a positive value:
    ``"2ω−ωF"``, ``"ω+ωF"``; call it with the operands swapped when the value is negative."""
    sign = "+" if b > 0 else _MINUS
    return f"{_term(a, label_a)}{sign}{_term(abs(b), label_b)}"


def harmonic_marks(
    max_order: float,
    ratios: Sequence[float] = (1.0,),
    labels: Sequence[str] = ("ω",),
    max_combination: int = 2,
) -> list[tuple[float, str]]:
    """Frequencies to mark on a spectrum: harmonics of the excitations and their combinations.

    Parameters
    ----------
    max_order : float
        Highest frequency marked, in mesh orders (> 0).
    ratios : sequence of float
        Base frequencies in mesh orders, each > 0: 1 for the mesh frequency ωh, ωF/ωh for a
        second excitation.
    labels : sequence of str
        Label of each ratio; missing ones are ``"ω2"``, ``"ω3"``, ...
    max_combination : int
        Largest ``|a|``, ``|b|`` of the combination tones ``|a·ri + b·rj|`` (a, b nonzero) of
        every pair of ratios, formed only when there are two or more ratios.

    Returns
    -------
    list of (order, label)
        Harmonics ``k·r`` (``"ω"``, ``"2ω"``, ``"3ωF"``) and combinations (``"ω+ωF"``,
        ``"2ω−ωF"``, ``"ωF−ω"``: the label is written so that its value is positive), sorted by
        order, with ``0 < order <= max_order``. A frequency within 1e-9 of one already marked
        is not marked again; harmonics, then combinations of small coefficients, come first.
    """
    max_order = float(max_order)
    if not (np.isfinite(max_order) and max_order > 0.0):
        raise ValueError(f"max_order must be a positive number, got {max_order}")
    ratios = [float(r) for r in ratios]
    if not ratios or not all(np.isfinite(r) and r > 0.0 for r in ratios):
        raise ValueError(f"ratios must be one or more positive numbers, got {ratios}")
    labels = list(labels)
    if len(labels) > len(ratios):
        raise ValueError(f"{len(labels)} labels for {len(ratios)} ratios")
    labels += [f"ω{i + 1}" for i in range(len(labels), len(ratios))]
    if int(max_combination) != max_combination or max_combination < 1:
        raise ValueError(f"max_combination must be a positive integer, got {max_combination}")
    max_combination = int(max_combination)

    marks: list[tuple[float, str]] = []

    def add(frequency: float, label: str) -> None:
        if frequency <= _SAME_FREQUENCY or frequency > max_order + _SAME_FREQUENCY:
            return
        if any(abs(frequency - f) <= _SAME_FREQUENCY for f, _ in marks):
            return
        marks.append((frequency, label))

    for ratio, label in zip(ratios, labels, strict=True):
        for k in range(1, int(np.floor(max_order / ratio + _SAME_FREQUENCY)) + 1):
            add(k * ratio, _term(k, label))
    if len(ratios) > 1:
        pairs = [(i, j) for i in range(len(ratios)) for j in range(i + 1, len(ratios))]
        # small coefficients first, so that a duplicate keeps its simplest label
        coefficients = sorted(
            (
                (a, b)
                for a in range(1, max_combination + 1)
                for b in range(-max_combination, max_combination + 1)
                if b != 0
            ),
            key=lambda ab: (ab[0] + abs(ab[1]), ab[0], -ab[1]),
        )
        for a, b in coefficients:
            for i, j in pairs:
                value = a * ratios[i] + b * ratios[j]
                if value > 0.0:
                    add(value, _combination_label(a, labels[i], b, labels[j]))
                elif value < 0.0:  # b < 0: write it as |b|·rj − a·ri
                    add(-value, _combination_label(-b, labels[j], -a, labels[i]))
    marks.sort(key=lambda mark: mark[0])
    return marks
