"""Exact harmonic-by-harmonic condensation of the linear DOFs.

For harmonic ``k`` of the base frequency ``w`` the complex dynamic stiffness is

    D_k = K - (k w)^2 M + i k w C        (D_0 = K)

acting on complex amplitudes ``Z_k = Xck - i Xsk`` (``x = Re sum Z_k e^{i k w t}``).
Split the DOFs into retained ``r`` (those carrying the nonlinear force) and
eliminated ``l``. Because the nonlinear force acts on ``r`` only, the ``l`` rows
are linear and are solved exactly, per harmonic:

    Z_l = D_ll^-1 (F_l - D_lr Z_r)
    S_k = D_rr - D_rl D_ll^-1 D_lr,   G_k = F_r - D_rl D_ll^-1 F_l
    residual on r:  S_k Z_r - G_k - Fnl_k = 0

``D_ll`` must be regular for every ``k = 0..Nh``: the linear structure with the
retained DOFs clamped must have no undamped resonance at a retained harmonic
``k w`` and, for ``k = 0``, must be statically determined (no rigid-body mode
once the retained DOFs are clamped). Otherwise
:class:`SingularDynamicStiffnessError` is raised.

In the real sine-cosine layout, a complex matrix ``S = Sr + i Si`` acts on the
``(cos, sin)`` pair of harmonic ``k`` as the real block ``[[Sr, Si], [-Si, Sr]]``.
"""

from __future__ import annotations

import hashlib
import warnings
from collections import OrderedDict
from dataclasses import dataclass
from weakref import WeakKeyDictionary

import numpy as np
import scipy.linalg as sla

from texstab.hbm.fourier import from_complex, n_coefficients, to_complex
from texstab.hbm.system import Excitation, LinearSystem

#: Reciprocal condition number of ``D_ll`` below which it is declared singular.
RCOND_MIN = 1e3 * np.finfo(float).eps


class SingularDynamicStiffnessError(np.linalg.LinAlgError):
    """The dynamic stiffness of the eliminated DOFs is singular at some harmonic."""


def dynamic_stiffness(system: LinearSystem, frequency: float) -> np.ndarray:
    """``K - Omega^2 M + i Omega C`` at angular frequency ``Omega`` [rad/s], shape (N, N)."""
    return system.K - frequency**2 * system.M + 1j * frequency * system.C


def complex_to_real_blocks(blocks: np.ndarray) -> np.ndarray:
    """Real harmonic-major matrix from per-harmonic complex blocks.

    Parameters
    ----------
    blocks : ndarray, shape (Nh+1, n, n), complex
        ``S_k``; the imaginary part of ``S_0`` is ignored.

    Returns
    -------
    ndarray, shape ((2Nh+1) n, (2Nh+1) n)
        Block diagonal in the harmonic order, acting on ``X.ravel()`` with ``X`` of
        shape ``(2Nh+1, n)``.
    """
    nh = blocks.shape[0] - 1
    n = blocks.shape[1]
    size = n_coefficients(nh)
    out = np.zeros((size, n, size, n))
    out[0, :, 0, :] = blocks[0].real
    k = np.arange(1, nh + 1)
    c, s = 2 * k - 1, 2 * k
    sr, si = blocks[1:].real, blocks[1:].imag
    out[c, :, c, :] = sr
    out[c, :, s, :] = si
    out[s, :, c, :] = -si
    out[s, :, s, :] = sr
    return out.reshape(size * n, size * n)


def _factor(d: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sla.LinAlgWarning)  # judged by gecon below
        lu, piv = sla.lu_factor(d, check_finite=False)
    (gecon,) = sla.get_lapack_funcs(("gecon",), (lu,))
    rcond, info = gecon(lu, np.linalg.norm(d, 1), norm="1")
    if info != 0 or not rcond > RCOND_MIN:
        raise SingularDynamicStiffnessError(
            f"dynamic stiffness of the condensed (linear) DOFs is singular at harmonic {k} "
            f"(reciprocal condition number {rcond:.2e}): the structure with the nonlinear "
            "DOFs clamped has a resonance at this harmonic or, for k = 0, a rigid-body mode"
        )
    return lu, piv


def _schur_derivative(
    dd: np.ndarray,
    df: np.ndarray,
    y: np.ndarray,
    u: np.ndarray,
    wt: np.ndarray,
    r: np.ndarray,
    el: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Derivative of ``S = D_rr - W D_lr`` and ``G = F_r - W F_l`` (``W = D_rl D_ll^-1``).

    ``dd``, ``df``: derivatives of ``D`` (N, N) and ``F`` (N,); ``y = D_ll^-1 D_lr``,
    ``u = D_ll^-1 F_l``, ``wt = W``. Uses ``dW = (dD_rl - W dD_ll) D_ll^-1``.
    """
    d_stiff = _stiffness_derivative(dd, y, wt, r, el)
    d_exc = _excitation_derivative(df[r], df[el], dd[np.ix_(r, el)], dd[np.ix_(el, el)], u, wt)
    return d_stiff, d_exc


def _stiffness_derivative(
    dd: np.ndarray, y: np.ndarray, wt: np.ndarray, r: np.ndarray, el: np.ndarray
) -> np.ndarray:
    """``dS`` of :func:`_schur_derivative`."""
    dd_rl, dd_ll = dd[np.ix_(r, el)], dd[np.ix_(el, el)]
    return dd[np.ix_(r, r)] - dd_rl @ y - wt @ (dd[np.ix_(el, r)] - dd_ll @ y)


def _excitation_derivative(
    df_r: np.ndarray | float,
    df_l: np.ndarray | float,
    dd_rl: np.ndarray,
    dd_ll: np.ndarray,
    u: np.ndarray,
    wt: np.ndarray,
) -> np.ndarray:
    """``dG`` of :func:`_schur_derivative` from the blocks ``dF_r``, ``dF_l``, ``dD_rl``,
    ``dD_ll`` (``dF = 0``: pass 0.0)."""
    return df_r - dd_rl @ u - wt @ (df_l - dd_ll @ u)


@dataclass(frozen=True, eq=False)
class CondensedSystem:
    """Linear part of the harmonic balance reduced to the retained DOFs.

    Attributes
    ----------
    n_harmonics : int
        ``Nh``.
    w : float
        Base angular frequency [rad/s].
    n_dofs : int
        ``N``, all DOFs.
    retained : ndarray of int, shape (nr,)
        Indices of the retained DOFs in the full model (order of the unknowns).
    eliminated : ndarray of int, shape (N - nr,)
        Indices of the condensed DOFs.
    stiffness : ndarray, shape (Nh+1, nr, nr), complex
        ``S_k`` [N/m].
    stiffness_dw : ndarray, shape (Nh+1, nr, nr), complex
        ``dS_k/dw`` at fixed matrices [N s/m].
    excitation : ndarray, shape (Nh+1, nr), complex
        ``G_k`` [N].
    excitation_dw : ndarray, shape (Nh+1, nr), complex
        ``dG_k/dw`` at fixed matrices and force harmonics [N s].
    recovery_matrix : ndarray, shape (Nh+1, N - nr, nr), complex
        ``D_ll^-1 D_lr``.
    recovery_offset : ndarray, shape (Nh+1, N - nr), complex
        ``D_ll^-1 F_l`` [m].
    left_factor : ndarray, shape (Nh+1, nr, N - nr), complex
        ``D_rl D_ll^-1``.
    """

    n_harmonics: int
    w: float
    n_dofs: int
    retained: np.ndarray
    eliminated: np.ndarray
    stiffness: np.ndarray
    stiffness_dw: np.ndarray
    excitation: np.ndarray
    excitation_dw: np.ndarray
    recovery_matrix: np.ndarray
    recovery_offset: np.ndarray
    left_factor: np.ndarray

    @property
    def n_retained(self) -> int:
        """``nr``."""
        return self.retained.size

    def linear_matrix(self) -> np.ndarray:
        """Real matrix of ``S``, shape ``((2Nh+1) nr, (2Nh+1) nr)`` (harmonic-major)."""
        return complex_to_real_blocks(self.stiffness)

    def linear_matrix_dw(self) -> np.ndarray:
        """Real matrix of ``dS/dw``, shape ``((2Nh+1) nr, (2Nh+1) nr)``."""
        return complex_to_real_blocks(self.stiffness_dw)

    def real_excitation(self) -> np.ndarray:
        """Reduced excitation in the real layout, shape ``(2Nh+1, nr)`` [N]."""
        return from_complex(self.excitation)

    def real_excitation_dw(self) -> np.ndarray:
        """``dG/dw`` in the real layout, shape ``(2Nh+1, nr)``."""
        return from_complex(self.excitation_dw)

    def parameter_derivative(
        self, d_system: LinearSystem, d_excitation: Excitation | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Derivatives of ``S_k`` and ``G_k`` with respect to a parameter ``p`` at fixed ``w``.

        Parameters
        ----------
        d_system : LinearSystem
            ``dM/dp, dC/dp, dK/dp`` (N, N) (e.g. the gyroscopic and circulatory
            matrices for ``p = Omega``).
        d_excitation : Excitation, optional
            ``d f_ext/dp`` harmonics (e.g. ``2 m e Omega`` for an unbalance); default 0.

        Returns
        -------
        dS : ndarray, shape (Nh+1, nr, nr), complex
        dG : ndarray, shape (Nh+1, nr), complex
        """
        n, nk = self.n_dofs, self.n_harmonics + 1
        if d_system.n_dofs != n:
            raise ValueError(f"d_system has {d_system.n_dofs} DOFs, expected {n}")
        if d_excitation is None:
            dfz = np.zeros((nk, n), dtype=complex)
        else:
            dfz = to_complex(d_excitation.truncated(self.n_harmonics))
        r, el = self.retained, self.eliminated
        d_stiff = np.empty((nk, r.size, r.size), dtype=complex)
        d_exc = np.empty((nk, r.size), dtype=complex)
        for k in range(nk):
            dd = dynamic_stiffness(d_system, k * self.w)
            if el.size == 0:
                d_stiff[k], d_exc[k] = dd, dfz[k]
                continue
            d_stiff[k], d_exc[k] = _schur_derivative(
                dd,
                dfz[k],
                self.recovery_matrix[k],
                self.recovery_offset[k],
                self.left_factor[k],
                r,
                el,
            )
        return d_stiff, d_exc

    def recover(self, harmonics_retained: np.ndarray) -> np.ndarray:
        """Harmonics of all DOFs from those of the retained DOFs.

        Parameters
        ----------
        harmonics_retained : ndarray, shape (2Nh+1, nr)

        Returns
        -------
        ndarray, shape (2Nh+1, N)
        """
        zr = to_complex(harmonics_retained)  # (Nh+1, nr)
        zl = self.recovery_offset - np.einsum("klr,kr->kl", self.recovery_matrix, zr)
        out = np.empty((n_coefficients(self.n_harmonics), self.n_dofs))
        out[:, self.retained] = harmonics_retained
        if self.eliminated.size:
            out[:, self.eliminated] = from_complex(zl)
        return out


def condense(
    system: LinearSystem,
    excitation: Excitation,
    retained: np.ndarray,
    w: float,
    n_harmonics: int,
) -> CondensedSystem:
    """Condense the linear DOFs exactly, harmonic by harmonic.

    Parameters
    ----------
    system : LinearSystem
        ``M, C, K`` of shape (N, N), evaluated at the current speed.
    excitation : Excitation
        Harmonics of the external force; orders above ``n_harmonics`` must be zero.
    retained : array of int, shape (nr,)
        DOFs kept as unknowns (at least the nonlinear DOFs). All DOFs: no condensation.
    w : float
        Base angular frequency [rad/s], ``> 0``.
    n_harmonics : int
        ``Nh``.

    Returns
    -------
    CondensedSystem

    Raises
    ------
    SingularDynamicStiffnessError
        If ``D_ll`` is singular at some harmonic ``k = 0..Nh``.
    """
    n = system.n_dofs
    if excitation.n_dofs != n:
        raise ValueError(f"excitation has {excitation.n_dofs} DOFs, system {n}")
    retained = np.asarray(retained, dtype=int).ravel()
    if retained.size == 0 or len(set(retained.tolist())) != retained.size:
        raise ValueError("retained DOFs must be a non-empty set of distinct indices")
    if retained.min() < 0 or retained.max() >= n:
        raise ValueError(f"retained DOF index out of range 0..{n - 1}")
    eliminated = np.setdiff1d(np.arange(n), retained)
    fz = to_complex(excitation.truncated(n_harmonics))  # (Nh+1, N)
    r, el = retained, eliminated
    nr, ne = r.size, el.size
    nk = n_harmonics + 1
    op = _condensed_operator(system, retained, eliminated, float(w), n_harmonics)
    exc = np.empty((nk, nr), dtype=complex)
    exc_dw = np.empty_like(exc)
    rec_off = np.empty((nk, ne), dtype=complex)
    for k in range(nk):
        f = fz[k]
        if ne == 0:
            exc[k] = f
            exc_dw[k] = 0.0
            continue
        if not f.any():  # no force at this harmonic (the solve would give exact zeros)
            exc[k] = 0.0
            exc_dw[k] = 0.0
            rec_off[k] = 0.0
            continue
        u = sla.lu_solve(op.factors[k], f[el], check_finite=False)
        exc[k] = f[r] - op.d_rl[k] @ u
        exc_dw[k] = _excitation_derivative(0.0, 0.0, op.dd_rl[k], op.dd_ll[k], u,
                                           op.left_factor[k])  # dF/dw = 0
        rec_off[k] = u
    return CondensedSystem(
        n_harmonics=n_harmonics,
        w=float(w),
        n_dofs=n,
        retained=retained,
        eliminated=eliminated,
        stiffness=op.stiffness,
        stiffness_dw=op.stiffness_dw,
        excitation=exc,
        excitation_dw=exc_dw,
        recovery_matrix=op.recovery_matrix,
        recovery_offset=rec_off,
        left_factor=op.left_factor,
    )


@dataclass(frozen=True, eq=False)
class _Operator:
    """The excitation-independent part of :func:`condense` (shapes as in
    :class:`CondensedSystem`; ``factors[k]`` the LU of ``D_ll``, ``d_rl``, ``dd_rl``,
    ``dd_ll`` the blocks of ``D_k`` and ``dD_k/dw``). Read-only arrays (shared)."""

    factors: tuple
    stiffness: np.ndarray
    stiffness_dw: np.ndarray
    recovery_matrix: np.ndarray
    left_factor: np.ndarray
    d_rl: np.ndarray
    dd_rl: np.ndarray
    dd_ll: np.ndarray


#: the operators of the last few condensations, by the content of their matrices
#: (a threshold search condenses the same rotor at one speed for every unbalance)
_OPERATORS: OrderedDict[bytes, _Operator] = OrderedDict()
_OPERATORS_KEPT = 4


#: BLAKE2 digests of the matrices of the systems seen (a LinearSystem's arrays are
#: read-only copies, so its content is fixed for its lifetime)
_DIGESTS: WeakKeyDictionary[LinearSystem, bytes] = WeakKeyDictionary()


def _matrices_digest(system: LinearSystem) -> bytes:
    """Digest of the shapes, dtypes and bytes of ``M, C, K``, computed once per system."""
    digest = _DIGESTS.get(system)
    if digest is None:
        h = hashlib.blake2b(digest_size=20)
        for a in (system.M, system.C, system.K):
            h.update(repr((a.shape, a.dtype.str)).encode())
            h.update(np.ascontiguousarray(a).tobytes())
        digest = _DIGESTS[system] = h.digest()
    return digest


def _condensed_operator(
    system: LinearSystem, r: np.ndarray, el: np.ndarray, w: float, n_harmonics: int
) -> _Operator:
    """:class:`_Operator` of ``system`` at ``w``, computed once per content of ``M, C, K``,
    ``r``, ``w`` and ``Nh`` (a BLAKE2 digest of their bytes) and kept for the next call."""
    h = hashlib.blake2b(_matrices_digest(system), digest_size=20)
    h.update(repr((r.shape, r.dtype.str)).encode())
    h.update(np.ascontiguousarray(r).tobytes())
    h.update(np.array([w, n_harmonics], dtype=float).tobytes())
    key = h.digest()
    op = _OPERATORS.get(key)
    if op is not None:
        _OPERATORS.move_to_end(key)
        return op
    nr, ne = r.size, el.size
    nk = n_harmonics + 1
    stiff = np.empty((nk, nr, nr), dtype=complex)
    stiff_dw = np.empty_like(stiff)
    rec_mat = np.empty((nk, ne, nr), dtype=complex)
    left = np.empty((nk, nr, ne), dtype=complex)
    d_rls = np.empty((nk, nr, ne), dtype=complex)
    dd_rls = np.empty_like(d_rls)
    dd_lls = np.empty((nk, ne, ne), dtype=complex)
    factors = []
    for k in range(nk):
        kw = k * w
        d = dynamic_stiffness(system, kw)
        dd = -2.0 * k * kw * system.M + 1j * k * system.C  # dD_k/dw
        if ne == 0:
            stiff[k], stiff_dw[k] = d, dd
            continue
        lu = _factor(d[np.ix_(el, el)], k)
        d_rl, d_lr = d[np.ix_(r, el)], d[np.ix_(el, r)]
        y = sla.lu_solve(lu, d_lr, check_finite=False)
        wt = sla.lu_solve(lu, d_rl.T, trans=1, check_finite=False).T  # D_rl D_ll^-1
        stiff[k] = d[np.ix_(r, r)] - d_rl @ y
        dd_rl, dd_ll = dd[np.ix_(r, el)], dd[np.ix_(el, el)]
        stiff_dw[k] = _stiffness_derivative(dd, y, wt, r, el)
        rec_mat[k], left[k] = y, wt
        d_rls[k], dd_rls[k], dd_lls[k] = d_rl, dd_rl, dd_ll
        factors.append(lu)
    arrays = (stiff, stiff_dw, rec_mat, left, d_rls, dd_rls, dd_lls)
    for a in arrays:
        a.setflags(write=False)
    for lu, piv in factors:
        lu.setflags(write=False)
        piv.setflags(write=False)
    op = _Operator(tuple(factors), *arrays)
    _OPERATORS[key] = op
    while len(_OPERATORS) > _OPERATORS_KEPT:
        _OPERATORS.popitem(last=False)
    return op
