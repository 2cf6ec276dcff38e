"""Linear structural model and periodic excitation, the data the harmonic balance solves.

``M x'' + C x' + K x = f_ext(t) + f_nl(x_n, x_n')``, ``x`` in R^N. The matrices
are dense, real, square; ``C`` and ``K`` need not be symmetric (gyroscopic and
circulatory terms evaluated at the current speed by the caller).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from texstab.hbm.fourier import n_coefficients


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """Mass, damping and stiffness matrices, each ``(N, N)``.

    Attributes
    ----------
    M : ndarray, shape (N, N)
        Mass [kg] (regular, needed by Floquet analysis).
    C : ndarray, shape (N, N)
        Damping (+ gyroscopic) [N s/m].
    K : ndarray, shape (N, N)
        Stiffness (+ circulatory) [N/m].
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray

    def __post_init__(self) -> None:
        mats = [np.atleast_2d(_frozen(getattr(self, name))) for name in ("M", "C", "K")]
        n = mats[0].shape[0]
        for name, mat in zip(("M", "C", "K"), mats, strict=True):
            if mat.shape != (n, n):
                raise ValueError(f"{name} has shape {mat.shape}, expected ({n}, {n})")
            if not np.all(np.isfinite(mat)):
                raise ValueError(f"{name} contains non-finite values")
            object.__setattr__(self, name, mat)

    @property
    def n_dofs(self) -> int:
        """``N``."""
        return self.M.shape[0]


@dataclass(frozen=True, eq=False)
class Excitation:
    """Periodic external force as harmonics of the base frequency ``w``.

    Attributes
    ----------
    harmonics : ndarray, shape (2Nh_e+1, N)
        ``[F0, Fc1, Fs1, ...]`` per DOF [N]:
        ``f_ext(t) = F0 + sum_k Fck cos(k w t) + Fsk sin(k w t)``.
    """

    harmonics: np.ndarray

    def __post_init__(self) -> None:
        h = np.atleast_2d(_frozen(self.harmonics))
        if h.shape[0] % 2 != 1:
            raise ValueError("excitation harmonics must have 2 Nh + 1 rows")
        if not np.all(np.isfinite(h)):
            raise ValueError("excitation contains non-finite values")
        object.__setattr__(self, "harmonics", h)

    @property
    def n_dofs(self) -> int:
        """``N``."""
        return self.harmonics.shape[1]

    @property
    def n_harmonics(self) -> int:
        """Highest harmonic order stored, ``Nh_e``."""
        return (self.harmonics.shape[0] - 1) // 2

    @classmethod
    def from_components(
        cls,
        n_dofs: int,
        static: np.ndarray | None = None,
        cos: Mapping[int, np.ndarray] | None = None,
        sin: Mapping[int, np.ndarray] | None = None,
    ) -> Excitation:
        """Build from a static part and cosine/sine amplitudes per harmonic order.

        Parameters
        ----------
        n_dofs : int
            ``N``.
        static : ndarray, shape (N,), optional
            Constant force [N] (harmonic 0).
        cos, sin : mapping int -> ndarray (N,), optional
            ``{k: F_ck}`` and ``{k: F_sk}`` [N] for harmonic orders ``k >= 1``
            (``k = 1`` for an unbalance at ``w = Omega``, ``k = 2`` at ``w = Omega/2``).
        """
        cos = dict(cos or {})
        sin = dict(sin or {})
        orders = [k for k in (*cos, *sin)]
        if any(k < 1 for k in orders):
            raise ValueError("cos/sin harmonic orders must be >= 1")
        nh = max(orders, default=0)
        out = np.zeros((n_coefficients(nh), n_dofs))
        if static is not None:
            out[0] = static
        for k, value in cos.items():
            out[2 * k - 1] = value
        for k, value in sin.items():
            out[2 * k] = value
        return cls(out)

    def truncated(self, n_harmonics: int) -> np.ndarray:
        """Harmonics resized to ``(2 n_harmonics + 1, N)`` (zero padded).

        Raises ``ValueError`` if a nonzero harmonic above ``n_harmonics`` would be dropped.
        """
        size = n_coefficients(n_harmonics)
        h = self.harmonics
        if h.shape[0] > size and np.any(h[size:] != 0.0):
            raise ValueError(
                f"excitation has nonzero harmonics above order {n_harmonics}: increase n_harmonics"
            )
        out = np.zeros((size, h.shape[1]))
        m = min(size, h.shape[0])
        out[:m] = h[:m]
        return out
