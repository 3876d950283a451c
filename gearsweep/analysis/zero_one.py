"""The 0–1 test for chaos on a scalar series (Gottwald & Melbourne).

Gottwald & Melbourne, "A new test for chaos in deterministic systems", Proc. R. Soc. Lond. A
460 (2004) 603-611, and "On the implementation of the 0–1 test for chaos", SIAM J. Appl. Dyn.
Syst. 8 (2009) 129-145 (the correlation method used here). From a series φ(j),
j = 1..N (for a gear pair: the Poincaré samples of one observable, one per forcing period),
the translation variables

    p_c(n) = Σ_{j=1}^{n} φ(j) cos(j c),    q_c(n) = Σ_{j=1}^{n} φ(j) sin(j c)

are bounded for regular motion and behave like a Brownian motion for chaotic motion. Their
mean-square displacement

    M_c(n) = 1/(N - n) Σ_{j=1}^{N-n} [(p_c(j+n) - p_c(j))² + (q_c(j+n) - q_c(j))²]

for n = 1..n_cut (n_cut = N/10) grows linearly in n for chaos and stays bounded otherwise.
K_c = corr(n, D_c(n)) (Pearson), with the modified displacement D_c(n) = M_c(n) - V_osc(c, n),
V_osc = (E φ)² (1 - cos nc)/(1 - cos c); K is the median of K_c over c drawn uniformly in
(π/5, 4π/5), which removes the isolated resonant c of a regular series. K ≈ 1 means chaos,
K ≈ 0 regular motion.

Implementation choices:

* The mean of φ is subtracted before p, q are formed, so E φ = 0 and V_osc vanishes: the
  oscillatory term it removes in the paper is not generated in the first place (the K of the
  paper's formula on the raw series differs by O(1e-4) at N = 600). The paper's optional
  regularisation, a small noise term added to D_c, is not applied, so K is a deterministic
  function of φ and the seed.
* The c values are ``np.random.default_rng(seed).uniform(*c_range, n_c)``: the same on every
  worker for a given seed.
* M_c is computed from the FFT autocorrelation of z_c = p_c + i q_c, vectorised over blocks
  of c (O(n_c N log N)), not by the O(n_c N n_cut) double sum
  (:func:`mean_square_displacement`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "ZERO_ONE_CHAOTIC",
    "mean_square_displacement",
    "zero_one_test",
    "zero_one_verdict",
]

ZERO_ONE_CHAOTIC = 0.5  # K above this: chaotic

_CHUNK_BYTES = 1 << 19  # complex work buffer per block of c values (512 KiB: stays in cache)
_BLOCK = 64  # longest run of exp(i c k) products from one exact exponential
_FIXED_POINT = 1e-12  # relative standard deviation below which the series is a fixed point
_FFT_OUT = np.lib.NumpyVersion(np.__version__) >= "2.0.0"  # numpy.fft functions take out=


def _fast_length(n: int) -> int:
    """Smallest 2^a 3^b 5^c >= n (a cheap FFT length)."""
    best = 1 << max(0, (n - 1).bit_length())
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            m = p35
            while m < n:
                m *= 2
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


def mean_square_displacement(p: np.ndarray, q: np.ndarray, n_cut: int) -> np.ndarray:
    """Mean-square displacement of the translation variables for lags n = 1..n_cut.

    M(n) = 1/(N - n) Σ_{j=1}^{N-n} [(p(j+n) - p(j))² + (q(j+n) - q(j))²], computed from the
    FFT autocorrelation of z = p + i q in O(N log N) per row.

    Parameters
    ----------
    p, q : (N,) or (n_c, N) float
        Translation variables, one row per c.
    n_cut : int
        Largest lag, 1 <= n_cut < N.

    Returns
    -------
    (n_cut,) or (n_c, n_cut) float
        M(1), ..., M(n_cut), in the squared unit of p.
    """
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    if p.shape != q.shape or p.ndim not in (1, 2):
        raise ValueError(f"p and q must be (N,) or (n_c, N) of one shape, got {p.shape}, {q.shape}")
    size = p.shape[-1]
    if int(n_cut) != n_cut or not 1 <= n_cut < size:
        raise ValueError(f"n_cut must be an integer in [1, {size - 1}], got {n_cut}")
    n_cut = int(n_cut)
    rows = p.reshape(-1, size)
    buffer = np.zeros((rows.shape[0], _fast_length(size + n_cut)), dtype=complex)
    buffer[:, :size].real = rows
    buffer[:, :size].imag = q.reshape(-1, size)
    work = _Work(rows.shape[0], buffer.shape[-1])
    return _msd_in_place(buffer, size, n_cut, work).reshape(p.shape[:-1] + (n_cut,))


class _Work:
    """Real work arrays of :func:`_msd_in_place` for up to ``rows`` rows of FFT length
    ``length``, allocated once and reused over the blocks of c (fresh memory for every block
    costs more in page faults than the FFTs do)."""

    def __init__(self, rows: int, length: int) -> None:
        half = length // 2 + 1
        self.power = np.empty((rows, half))
        self.mirror = np.empty((rows, half - 1))
        self.correlation = np.empty((rows, length))


def _fft_in_place(buffer: np.ndarray) -> None:
    if _FFT_OUT:
        np.fft.fft(buffer, axis=-1, out=buffer)
    else:  # numpy < 2
        buffer[...] = np.fft.fft(buffer, axis=-1)


def _irfft_into(spectrum: np.ndarray, length: int, out: np.ndarray) -> None:
    if _FFT_OUT:
        np.fft.irfft(spectrum, length, axis=-1, out=out)
    else:  # numpy < 2
        out[...] = np.fft.irfft(spectrum, length, axis=-1)


def _msd_in_place(buffer: np.ndarray, size: int, n_cut: int, work: _Work) -> np.ndarray:
    """Mean-square displacement of the rows z = p + i q held in ``buffer[:, :size]``.

    ``buffer`` is (m, L) complex, C-contiguous, zero in columns >= size, L >= size + n_cut; it
    is overwritten. Returns (m, n_cut).

    (N - n) M(n) = Σ_{j<N-n} |z_j|² + Σ_{j>=n} |z_j|² - 2 Re R(n), R(n) = Σ_j z_{j+n} z̄_j
    = 2 R(0) - Σ_{j<n} |z_j|² - Σ_{j>=N-n} |z_j|² - 2 Re R(n).
    The circular autocorrelation of z padded by at least n_cut zeros is the linear one for
    lags 0..n_cut; its real part is the inverse real FFT of the even part of |Z|². The
    cancellation in this sum costs a relative rounding error of about 1e-16 N max|z|² / M(n)
    (1e-10 for a resonant c at N = 2000, where z grows like n): immaterial to a correlation.
    """
    rows, length = buffer.shape
    half = length // 2 + 1
    parts = buffer.view(np.float64)  # real and imaginary parts, interleaved
    head = parts[:, : 2 * n_cut].reshape(rows, n_cut, 2)
    tail = parts[:, 2 * (size - n_cut) : 2 * size].reshape(rows, n_cut, 2)[:, ::-1]
    leading = np.cumsum(np.einsum("rjk,rjk->rj", head, head), axis=-1)  # Σ_{j<n} |z_j|²
    trailing = np.cumsum(np.einsum("rjk,rjk->rj", tail, tail), axis=-1)  # Σ_{j>=N-n} |z_j|²

    _fft_in_place(buffer)
    # 2 × the even part of |Z|²: bin k plus bin -k = length - k, from the squared real and
    # imaginary parts (interleaved in the float view). Bin 0 is its own mirror and is left
    # single: it adds one constant to every lag, which cancels in R(0) - Re R(n).
    squares = parts
    np.square(squares, out=squares)
    power = work.power[:rows]
    np.add(squares[:, 0 : 2 * half : 2], squares[:, 1 : 2 * half : 2], out=power)
    mirror = work.mirror[:rows]  # bins length-1 down to length-half+1
    last, stop = 2 * (length - 1), 2 * (length - half)
    np.add(squares[:, last:stop:-2], squares[:, last + 1 : stop + 1 : -2], out=mirror)
    power[:, 1:] += mirror
    correlation = work.correlation[:rows]
    _irfft_into(power, length, correlation)  # 2 Re R(n) + a constant
    lags = np.arange(1, n_cut + 1)
    return (correlation[:, :1] - leading - trailing - correlation[:, 1 : n_cut + 1]) / (size - lags)


def _unit_phasors(angle: np.ndarray) -> np.ndarray:
    """exp(i angle), from the real cosine and sine (several times faster than complex exp)."""
    out = np.empty(angle.shape, dtype=complex)
    np.cos(angle, out=out.real)
    np.sin(angle, out=out.imag)
    return out


def _translation_variables(
    buffer: np.ndarray, phi_blocks: np.ndarray, within: np.ndarray, starts: np.ndarray, size: int
) -> None:
    """Write z_c(n) = p_c(n) + i q_c(n) = Σ_{j<=n} φ(j) exp(i j c), n = 1..N, into
    ``buffer[:, :N]`` (zeros after it).

    ``buffer`` is (m, L) complex, C-contiguous; ``phi_blocks`` (L / B, B) is φ zero-padded to L
    in blocks of B; exp(i c j) = exp(i c b) exp(i c k) for j = b + k, with ``starts``
    (m, L / B) = exp(i c b) and ``within`` (m, B) = exp(i c k), k = 1..B: two small tables of
    phasors and one product instead of a full table, as accurate (~1e-16 c j).
    """
    rows, length = buffer.shape
    blocks = buffer.reshape(rows, *phi_blocks.shape)
    np.multiply(within[:, None, :], phi_blocks, out=blocks)
    blocks *= starts[:, :, None]
    z = buffer[:, :size]
    np.cumsum(z, axis=-1, out=z)


def zero_one_test(
    phi: np.ndarray,
    n_c: int = 100,
    seed: int = 0,
    c_range: tuple[float, float] = (math.pi / 5, 4 * math.pi / 5),
    n_cut: int | None = None,
    min_samples: int = 100,
) -> float:
    """Gottwald–Melbourne 0–1 test (correlation method, median over c) of a scalar series.

    Parameters
    ----------
    phi : (N,) float
        The series, e.g. Poincaré samples of one observable (any unit), oldest first;
        non-finite samples are dropped.
    n_c : int
        Number of random c values.
    seed : int
        Seed of ``np.random.default_rng`` drawing c uniformly in ``c_range``.
    c_range : (2,) float
        Interval of c, radians per sample.
    n_cut : int, optional
        Largest lag of the mean-square displacement; default ``N // 10`` (N after dropping).
        Must satisfy 2 <= n_cut < N.
    min_samples : int
        Fewer finite samples than this give NaN.

    Returns
    -------
    float
        K in [-1, 1]: ≈ 1 chaotic, ≈ 0 regular; 0.0 for a constant series (a fixed point,
        standard deviation below 1e-12 max(1, max |φ|)); NaN for too few samples.
    """
    phi = np.asarray(phi, dtype=float)
    if phi.ndim != 1:
        raise ValueError(f"phi must be one-dimensional, got shape {phi.shape}")
    if int(n_c) != n_c or n_c < 1:
        raise ValueError(f"n_c must be a positive integer, got {n_c}")
    phi = phi[np.isfinite(phi)]
    size = phi.size
    if size < max(int(min_samples), 1):
        return float("nan")
    scale = max(1.0, float(np.max(np.abs(phi))))
    if float(np.std(phi)) < _FIXED_POINT * scale:
        return 0.0
    phi = phi - np.mean(phi)
    n_cut = size // 10 if n_cut is None else n_cut
    if int(n_cut) != n_cut or not 2 <= n_cut < size:
        raise ValueError(f"n_cut must be an integer in [2, {size - 1}], got {n_cut}")
    n_cut = int(n_cut)

    c = np.random.default_rng(seed).uniform(c_range[0], c_range[1], int(n_c))
    # a few c at a time in one reused buffer: fresh memory for all c at once costs more in page
    # faults than the FFTs do
    length = _fast_length(size + n_cut)
    block = max(d for d in range(1, _BLOCK + 1) if length % d == 0)
    chunk = max(1, min(c.size, _CHUNK_BYTES // (16 * length)))
    phi_blocks = np.zeros(length)
    phi_blocks[:size] = phi
    phi_blocks = phi_blocks.reshape(length // block, block)
    within = _unit_phasors(np.outer(c, np.arange(1, block + 1)))
    starts = _unit_phasors(np.outer(c, np.arange(0, length, block)))
    buffer = np.empty((chunk, length), dtype=complex)
    work = _Work(chunk, length)
    displacement = np.empty((c.size, n_cut))  # D_c = M_c: V_osc = 0 as E φ = 0
    for start in range(0, c.size, chunk):
        rows = slice(start, min(start + chunk, c.size))
        block_buffer = buffer[: rows.stop - rows.start]
        _translation_variables(block_buffer, phi_blocks, within[rows], starts[rows], size)
        displacement[rows] = _msd_in_place(block_buffer, size, n_cut, work)

    lags = np.arange(1, n_cut + 1, dtype=float)
    lags -= lags.mean()
    centred = displacement - displacement.mean(axis=-1, keepdims=True)
    spread = np.sqrt(np.sum(centred**2, axis=-1) * np.sum(lags**2))
    with np.errstate(invalid="ignore", divide="ignore"):
        # einsum, not a BLAS product: a threaded BLAS call costs more than this little work
        k_c = np.einsum("cn,n->c", centred, lags) / spread
    k_c = k_c[np.isfinite(k_c)]
    if k_c.size == 0:
        return float("nan")
    return float(np.clip(np.median(k_c), -1.0, 1.0))


def zero_one_verdict(K: np.ndarray | float) -> np.ndarray | bool:
    """Chaotic by the 0–1 test: ``K > ZERO_ONE_CHAOTIC`` (NaN is not chaotic).

    Parameters
    ----------
    K : float or (...) float array
        Results of :func:`zero_one_test`.

    Returns
    -------
    bool for a scalar, else (...) bool array
    """
    arr = np.asarray(K, dtype=float)
    with np.errstate(invalid="ignore"):
        out = arr > ZERO_ONE_CHAOTIC
    return bool(out) if arr.ndim == 0 else out
