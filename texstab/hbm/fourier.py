"""Real sine-cosine Fourier representation of periodic signals.

Layout (used everywhere in :mod:`texstab.hbm`): a periodic signal of base angular
frequency ``w`` truncated at ``Nh`` harmonics is stored as ``2 Nh + 1`` real
coefficients ordered ::

    X = [X0, Xc1, Xs1, Xc2, Xs2, ..., XcNh, XsNh]
    x(t) = X0 + sum_k ( Xck cos(k w t) + Xsk sin(k w t) )

so index ``0`` is the mean, ``2k - 1`` the cosine and ``2k`` the sine of harmonic
``k``. Several signals (degrees of freedom) are stacked along a second axis:
harmonics arrays have shape ``(2 Nh + 1, n)``, time samples ``(Nt, n)``.

Time samples are equally spaced over one period, ``t_j = j T / Nt`` with
``T = 2 pi / w``, i.e. phases ``tau_j = w t_j = 2 pi j / Nt``, ``j = 0..Nt-1``.

Choice of implementation (measured, see ``docs/theory/hbm.md``): the operators are
precomputed dense matrices of shape ``(Nt, 2Nh+1)`` (synthesis) and
``(2Nh+1, Nt)`` (analysis). For the sizes of harmonic balance (Nh <= ~30,
Nt <= ~512, tens of signals) a dense matrix product is as fast as ``numpy.fft``
(both a few microseconds) and, unlike the FFT, it also gives the matrix form
that the exact AFT Jacobian needs. :func:`analyse_fft` is kept as an
independent FFT route used by the tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def n_coefficients(n_harmonics: int) -> int:
    """Number of real coefficients ``2 Nh + 1`` for ``Nh`` harmonics."""
    return 2 * n_harmonics + 1


def harmonic_orders(n_harmonics: int) -> np.ndarray:
    """Harmonic order of each coefficient, shape ``(2Nh+1,)``: ``[0, 1, 1, 2, 2, ...]``."""
    return (np.arange(n_coefficients(n_harmonics)) + 1) // 2


def check_sampling(n_harmonics: int, n_samples: int) -> None:
    """Raise ``ValueError`` unless ``Nh >= 0`` and ``Nt >= 2 Nh + 1`` (no aliasing).

    ``Nt >= 2Nh+1`` only makes the linear operators exact (analysis inverts
    synthesis). A nonlinear force of polynomial degree ``p`` creates harmonics up
    to ``p Nh``; to keep their aliases out of the retained band use
    ``Nt >= (p + 1) Nh + 1``, in practice ``Nt >= 4 Nh`` or more.
    """
    if n_harmonics < 0:
        raise ValueError(f"n_harmonics must be >= 0, got {n_harmonics}")
    if n_samples < 2 * n_harmonics + 1:
        raise ValueError(
            f"n_samples = {n_samples} < 2 n_harmonics + 1 = {2 * n_harmonics + 1}: "
            "the harmonics cannot be recovered from the samples (aliasing); "
            f"use n_samples >= {4 * max(n_harmonics, 1)}"
        )


def sample_phases(n_samples: int, offset: float = 0.0) -> np.ndarray:
    """Phases ``tau_j = 2 pi (j + offset) / Nt`` [rad], shape ``(Nt,)``."""
    return 2.0 * np.pi * (np.arange(n_samples) + offset) / n_samples


def synthesis_matrix(n_harmonics: int, phases: np.ndarray) -> np.ndarray:
    """Matrix ``E`` with ``x(tau_j) = E @ X``, shape ``(len(phases), 2Nh+1)``.

    ``E[j, 0] = 1``, ``E[j, 2k-1] = cos(k tau_j)``, ``E[j, 2k] = sin(k tau_j)``.
    """
    phases = np.asarray(phases, dtype=float)
    k = np.arange(1, n_harmonics + 1)
    arg = phases[:, None] * k[None, :]
    out = np.empty((phases.size, n_coefficients(n_harmonics)))
    out[:, 0] = 1.0
    out[:, 1::2] = np.cos(arg)
    out[:, 2::2] = np.sin(arg)
    return out


def nabla_matrix(n_harmonics: int) -> np.ndarray:
    """Derivative with respect to the phase ``tau = w t``, shape ``(2Nh+1, 2Nh+1)``.

    ``d/dtau (c cos k tau + s sin k tau) = k s cos k tau - k c sin k tau``, so per
    harmonic the block acting on ``(c, s)`` is ``[[0, k], [-k, 0]]``. The time
    derivative is ``w * nabla``.
    """
    size = n_coefficients(n_harmonics)
    out = np.zeros((size, size))
    k = np.arange(1, n_harmonics + 1, dtype=float)
    ic = 2 * np.arange(1, n_harmonics + 1) - 1
    out[ic, ic + 1] = k
    out[ic + 1, ic] = -k
    return out


def _apply(matrix: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``matrix`` applied along axis 0 of ``values`` (any trailing shape)."""
    values = np.asarray(values, dtype=float)
    if values.ndim == 2:
        return matrix @ values
    flat = values.reshape(values.shape[0], -1)
    return (matrix @ flat).reshape(matrix.shape[0], *values.shape[1:])


@dataclass(frozen=True, eq=False)
class FourierBasis:
    """Precomputed synthesis/analysis operators for ``Nh`` harmonics and ``Nt`` samples.

    Attributes
    ----------
    n_harmonics : int
        ``Nh``, highest harmonic order kept.
    n_samples : int
        ``Nt``, samples per period (``>= 2Nh + 1``).
    synthesis : ndarray, shape (Nt, 2Nh+1)
        ``E``: harmonics -> samples, ``x = E @ X``.
    analysis : ndarray, shape (2Nh+1, Nt)
        ``A``: samples -> harmonics (discrete Fourier transform), ``X = A @ x``,
        ``A @ E = I`` exactly.
    nabla : ndarray, shape (2Nh+1, 2Nh+1)
        Derivative with respect to the phase; ``x' = w E @ nabla @ X``.
    synthesis_derivative : ndarray, shape (Nt, 2Nh+1)
        ``E @ nabla`` (derivative with respect to the phase at the samples).
    """

    n_harmonics: int
    n_samples: int
    synthesis: np.ndarray = field(init=False, repr=False)
    analysis: np.ndarray = field(init=False, repr=False)
    nabla: np.ndarray = field(init=False, repr=False)
    synthesis_derivative: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        check_sampling(self.n_harmonics, self.n_samples)
        phases = sample_phases(self.n_samples)
        e = synthesis_matrix(self.n_harmonics, phases)
        a = e.T * (2.0 / self.n_samples)
        a[0] *= 0.5
        nab = nabla_matrix(self.n_harmonics)
        for name, value in (
            ("synthesis", e),
            ("analysis", a),
            ("nabla", nab),
            ("synthesis_derivative", e @ nab),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n_coefficients(self) -> int:
        """``2 Nh + 1``."""
        return n_coefficients(self.n_harmonics)

    @property
    def phases(self) -> np.ndarray:
        """Sample phases ``tau_j = 2 pi j / Nt`` [rad], shape ``(Nt,)``."""
        return sample_phases(self.n_samples)

    def to_time(self, harmonics: np.ndarray) -> np.ndarray:
        """Samples ``x(t_j)`` from harmonics, shape ``(2Nh+1, ...) -> (Nt, ...)``."""
        return _apply(self.synthesis, harmonics)

    def to_time_derivative(self, harmonics: np.ndarray, w: float) -> np.ndarray:
        """Samples of ``dx/dt`` [unit/s] for base angular frequency ``w`` [rad/s].

        Shape ``(2Nh+1, ...) -> (Nt, ...)``.
        """
        return w * _apply(self.synthesis_derivative, harmonics)

    def to_harmonics(self, samples: np.ndarray) -> np.ndarray:
        """Harmonics from samples (DFT), shape ``(Nt, ...) -> (2Nh+1, ...)``."""
        return _apply(self.analysis, samples)


def analyse_fft(samples: np.ndarray, n_harmonics: int) -> np.ndarray:
    """Harmonics of equally spaced samples by ``numpy.fft.rfft``.

    Same result as :meth:`FourierBasis.to_harmonics`, computed independently.

    Parameters
    ----------
    samples : ndarray, shape (Nt, ...)
        One period of samples at ``tau_j = 2 pi j / Nt``.
    n_harmonics : int
        ``Nh`` with ``2Nh + 1 <= Nt``.

    Returns
    -------
    ndarray, shape (2Nh+1, ...)
    """
    samples = np.asarray(samples, dtype=float)
    n_samples = samples.shape[0]
    check_sampling(n_harmonics, n_samples)
    spec = np.fft.rfft(samples, axis=0)[: n_harmonics + 1] * (2.0 / n_samples)
    out = np.empty((n_coefficients(n_harmonics), *samples.shape[1:]))
    out[0] = 0.5 * spec[0].real
    out[1::2] = spec[1:].real
    out[2::2] = -spec[1:].imag
    return out


def synthesise_fft(harmonics: np.ndarray, n_samples: int) -> np.ndarray:
    """Samples from harmonics by ``numpy.fft.irfft``, shape ``(2Nh+1, ...) -> (Nt, ...)``."""
    harmonics = np.asarray(harmonics, dtype=float)
    n_harmonics = (harmonics.shape[0] - 1) // 2
    check_sampling(n_harmonics, n_samples)
    spec = np.zeros((n_samples // 2 + 1, *harmonics.shape[1:]), dtype=complex)
    spec[0] = harmonics[0]
    spec[1 : n_harmonics + 1] = 0.5 * (harmonics[1::2] - 1j * harmonics[2::2])
    return np.fft.irfft(spec, n=n_samples, axis=0) * n_samples


def amplitudes(harmonics: np.ndarray) -> np.ndarray:
    """Amplitude ``sqrt(Xck^2 + Xsk^2)`` of harmonics ``k = 1..Nh``, shape ``(Nh, ...)``."""
    harmonics = np.asarray(harmonics, dtype=float)
    return np.hypot(harmonics[1::2], harmonics[2::2])


def to_complex(harmonics: np.ndarray) -> np.ndarray:
    """Complex amplitudes ``Z_k = Xck - i Xsk`` (``Z_0 = X0``), shape ``(Nh+1, ...)``.

    With this convention ``x(t) = Re(sum_k Z_k exp(i k w t))``.
    """
    harmonics = np.asarray(harmonics, dtype=float)
    out = np.empty(((harmonics.shape[0] + 1) // 2, *harmonics.shape[1:]), dtype=complex)
    out[0] = harmonics[0]
    out[1:] = harmonics[1::2] - 1j * harmonics[2::2]
    return out


def from_complex(complex_harmonics: np.ndarray) -> np.ndarray:
    """Inverse of :func:`to_complex`: ``(Nh+1, ...)`` complex -> ``(2Nh+1, ...)`` real.

    The imaginary part of ``Z_0`` is discarded (it must be zero for a real signal).
    """
    z = np.asarray(complex_harmonics)
    out = np.empty((2 * z.shape[0] - 1, *z.shape[1:]))
    out[0] = z[0].real
    out[1::2] = z[1:].real
    out[2::2] = -z[1:].imag
    return out
