"""Linear modes at given spin speeds: damped frequencies, damping, whirl, shapes.

For each speed Omega the first-order form of ``M x'' + C x' + K x = 0`` with
``C = Kb + C_ext + Omega G`` and ``K = K + Omega Kc + K_supports`` on the
unconstrained DOFs is solved with ``scipy.linalg.eig``, after deflating the free
rigid-body motions exactly and writing the elastic part in its undamped modes
(obtained from the inverse form for accuracy on the low modes; see
docs/theory/rotor.md section 8). Eigenvalues ``lambda = sigma + i omega_d`` are
kept with ``omega_d > 0`` only (each oscillating mode appears once), sorted by
ascending ``omega_d`` at each speed: Campbell diagrams plot ``frequencies`` against
speed branch by branch in this order (branches that cross swap indices).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg

from texstab.rotor.assembly import RotorModel
from texstab.rotor.rigid import free_rigid_motions
from texstab.rotor.supports import SupportKind, support_constraints

__all__ = [
    "CampbellData",
    "ModalResult",
    "campbell_data",
    "critical_speeds",
    "modes",
    "whirl_components",
]

WhirlKind = Literal["forward", "backward", "mixed"]


@dataclass(frozen=True, eq=False)
class ModalResult:
    """Modes of the rotor at one spin speed (m modes kept).

    Attributes:
        speed: spin speed Omega [rad/s].
        eigenvalues: (m,) complex eigenvalues ``sigma + i omega_d`` [rad/s], omega_d > 0,
            ascending omega_d.
        frequencies: (m,) damped natural frequencies ``omega_d`` [rad/s].
        damping_ratios: (m,) ``zeta = -sigma / |lambda|`` [-] (negative: unstable).
        log_decrements: (m,) ``delta = -2 pi sigma / omega_d`` [-].
        whirl: (m,) 'forward', 'backward' or 'mixed' (see :func:`whirl_components`).
        whirl_ratios: (m,) ``sum(r_f^2 - r_b^2) / sum(r_f^2 + r_b^2)`` over the nodes,
            in [-1, 1]: +1 purely forward circular, -1 purely backward.
        shapes: (N, m) complex displacement mode shapes over all model DOFs
            (constrained DOFs are 0), scaled so the largest translation is 1 (real).
        n_rigid: number of rigid-body motions left free by the supports and springs
            (0 to 4: translations and tilts), deflated before the eigen solution.
        growth_rate: largest real part over all non-rigid eigenvalues, including
            non-oscillating (overdamped) ones that are not kept [1/s].
    """

    speed: float
    eigenvalues: np.ndarray
    frequencies: np.ndarray
    damping_ratios: np.ndarray
    log_decrements: np.ndarray
    whirl: tuple[WhirlKind, ...]
    whirl_ratios: np.ndarray
    shapes: np.ndarray
    n_rigid: int
    growth_rate: float

    @property
    def stable(self) -> bool:
        """True when every non-zero eigenvalue has ``sigma < 0`` (``growth_rate < 0``)."""
        return self.growth_rate < 0.0


def whirl_components(shape: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward and backward circular orbit radii at every node of a mode shape.

    With ``u_x(t) = Re(a_x e^{i w t})``, ``u_y(t) = Re(a_y e^{i w t})`` (w > 0),
    ``u_x + i u_y = (a_x + i a_y)/2 e^{i w t} + (conj(a_x) + i conj(a_y))/2 e^{-i w t}``:
    a forward (x towards y, the spin sense) circle of radius ``|a_x + i a_y| / 2``
    plus a backward one of radius ``|a_x - i a_y| / 2``. The orbit is travelled
    forward iff ``r_f > r_b``, i.e. iff ``Im(conj(a_x) a_y) < 0``.

    Args:
        shape: (N,) complex mode shape, N = 4 n.

    Returns:
        ``(r_f, r_b)``, each (n,) [units of the shape].
    """
    ax = shape[0::4]
    ay = shape[1::4]
    return 0.5 * np.abs(ax + 1j * ay), 0.5 * np.abs(ax - 1j * ay)


def _classify(shape: np.ndarray, amp_tol: float = 1e-3) -> tuple[WhirlKind, float]:
    rf, rb = whirl_components(shape)
    amp = rf + rb
    tot = float(np.sum(rf**2 + rb**2))
    ratio = float(np.sum(rf**2 - rb**2)) / tot if tot > 0.0 else 0.0
    sig = amp > amp_tol * amp.max()
    d = rf[sig] - rb[sig]
    if np.all(d > 0.0):
        return "forward", ratio
    if np.all(d < 0.0):
        return "backward", ratio
    return "mixed", ratio


def _whirl_form(n_dof: int, dofs: np.ndarray) -> np.ndarray:
    """Hermitian S with v^H S v = sum over nodes of (r_f^2 - r_b^2), on ``dofs``."""
    S = np.zeros((n_dof, n_dof), dtype=complex)
    for i in range(n_dof // 4):
        S[4 * i, 4 * i + 1] = 0.5j
        S[4 * i + 1, 4 * i] = -0.5j
    return S[np.ix_(dofs, dofs)]


def _one_speed(
    model: RotorModel,
    speed: float,
    free: np.ndarray,
    K_add: np.ndarray,
    Nr: np.ndarray,
    n_modes: int | None,
    rigid_tol: float,
    degenerate_tol: float,
    max_damping_ratio: float,
    S: np.ndarray,
) -> ModalResult:
    ix = np.ix_(free, free)
    M = model.M[ix]
    Ks = (model.K + K_add)[ix]  # symmetric stiffness; the circulatory part is separate
    nf = free.size
    n0 = Nr.shape[1]
    ne = nf - n0
    # x = Nr q_r + E q_e with E = (I - Nr B)[:, J], B = Nr^T M, spanning the
    # M-orthogonal complement of the rigid motions (J: all free DOFs but n0 pivots
    # where Nr is best conditioned). Since K Nr = Kb Nr = Kc Nr = 0 exactly,
    # E^T K E = K[J, J], E^T Kb E = Kb[J, J], E^T Kc E = Kc[J, J] (no rounding mixes
    # in), and for
    # lambda != 0
    #   lambda q_r = -(C_rr q_r + C_re q_e),
    #   lambda M_ee v = C_er (C_rr q_r + C_re q_e) - C_ee v - K_ee q_e,  v = lambda q_e;
    # the zero eigenvalues drop out, except those of null(C_rr). The elastic part is
    # written in its undamped modes, K_ee Phi = M_ee Phi Lam, with the state
    # [q_r, y = Lam^1/2 p, v = p'], q_e = Phi p, whose entries scale like
    # frequencies rather than frequencies squared.
    B = Nr.T @ M
    if n0:
        piv = scipy.linalg.qr(Nr.T, pivoting=True, mode="r")[1][:n0]
        J = np.setdiff1d(np.arange(nf), piv)
    else:
        J = np.arange(nf)
    jj = np.ix_(J, J)
    E = -Nr @ B[:, J]
    E[J, np.arange(ne)] += 1.0
    Cr = (speed * model.G + model.C_ext)[ix]  # Kb annihilates rigid motions
    Mee = M[jj] - B[:, J].T @ B[:, J]
    # Undamped modes from the inverse (flexibility) form M_ee psi = mu K_ee psi,
    # mu = 1/omega^2: the low modes are its largest eigenvalues and come out to
    # relative precision even when (omega_max/omega_1)^2 approaches 1/eps (light or
    # finely meshed shafts), which the direct form cannot guarantee. K_ee is positive
    # definite once the rigid motions are deflated.
    try:
        mu, Psi = scipy.linalg.eigh(Mee, Ks[jj])
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            "the stiffness is not positive definite on the elastic subspace "
            "(rigid-body tolerance too tight or negative stiffness)"
        ) from exc
    mu, Psi = mu[::-1], Psi[:, ::-1]
    if ne:
        mu = np.maximum(mu, np.finfo(float).eps * mu[0])
    sq = 1.0 / np.sqrt(mu)  # undamped elastic frequencies [rad/s], ascending
    Phi = Psi * sq  # M_ee-orthonormal mode shapes
    Cee = Phi.T @ (model.Kb[ix][jj] + E.T @ Cr @ E) @ Phi
    Kce = speed * (Phi.T @ model.Kc[ix][jj] @ Phi)
    Crr = Nr.T @ Cr @ Nr
    Cre = (Nr.T @ Cr @ E) @ Phi / sq  # acts on y
    Cer = Phi.T @ (E.T @ Cr @ Nr)
    A = np.zeros((n0 + 2 * ne, n0 + 2 * ne))
    A[:n0, :n0] = -Crr
    A[:n0, n0 : n0 + ne] = -Cre
    A[n0 : n0 + ne, n0 + ne :] = np.diag(sq)
    A[n0 + ne :, :n0] = Cer @ Crr
    A[n0 + ne :, n0 : n0 + ne] = Cer @ Cre - np.diag(sq) - Kce / sq
    A[n0 + ne :, n0 + ne :] = -Cee
    lam, vec = scipy.linalg.eig(A)
    q_e = Phi @ (vec[n0 : n0 + ne] / sq[:, None])
    vec = Nr @ vec[:n0] + E @ q_e
    n_zero = 0
    if n0:
        c_scale = float(np.linalg.norm(Cr, 2))
        sv = np.linalg.svd(Crr, compute_uv=False)
        n_zero = int(np.sum(sv <= rigid_tol * max(c_scale, np.finfo(float).tiny)))
    zero = np.zeros(lam.size, dtype=bool)
    zero[np.argsort(np.abs(lam))[:n_zero]] = True
    growth = float(np.max(lam.real[~zero])) if np.any(~zero) else -np.inf
    keep = (~zero) & (lam.imag > 0.0) & (-lam.real < max_damping_ratio * np.abs(lam))
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(lam.imag, kind="stable")
    lam, vec = lam[order], vec[:, order]
    # Resolve degenerate pairs (isotropic rotor at rest) into forward/backward circles.
    j = 0
    while j < lam.size:
        k = j + 1
        while k < lam.size and abs(lam[k] - lam[j]) <= degenerate_tol * abs(lam[j]):
            k += 1
        if k - j > 1:
            V = vec[:, j:k]
            _w, W = scipy.linalg.eigh(V.conj().T @ S @ V, V.conj().T @ V)
            vec[:, j:k] = V @ W  # eigh orders backward (w < 0) first
            lam[j:k] = np.mean(lam[j:k])
        j = k
    if n_modes is not None:
        lam, vec = lam[:n_modes], vec[:, :n_modes]
    shapes = np.zeros((model.n_dof, lam.size), dtype=complex)
    shapes[free] = vec
    trans = np.zeros(model.n_dof, dtype=bool)
    trans[0::4] = trans[1::4] = True
    whirl: list[WhirlKind] = []
    ratios = np.empty(lam.size)
    for m in range(lam.size):
        v = shapes[:, m]
        a = np.abs(v) * trans
        big = int(np.argmax(a))
        if a[big] > 0.0:
            v = v / v[big]
        shapes[:, m] = v
        whirl_m, ratios[m] = _classify(v)
        whirl.append(whirl_m)
    freq = lam.imag.copy()
    zeta = -lam.real / np.abs(lam)
    return ModalResult(
        speed=float(speed),
        eigenvalues=lam,
        frequencies=freq,
        damping_ratios=zeta,
        log_decrements=-2.0 * np.pi * lam.real / freq,
        whirl=tuple(whirl),
        whirl_ratios=ratios,
        shapes=shapes,
        n_rigid=n0,
        growth_rate=growth,
    )


def modes(
    model: RotorModel,
    speeds: float | Sequence[float] | np.ndarray,
    supports: SupportKind = "free",
    support_positions: Sequence[float] = (),
    support_stiffness: float = 0.0,
    n_modes: int | None = None,
    rigid_tol: float = 1e-10,
    degenerate_tol: float = 1e-8,
    max_damping_ratio: float = 1.0,
) -> tuple[ModalResult, ...]:
    """Complex modes of the rotor at each spin speed.

    Supports (the model's ground springs and dampers are always included):

    * ``'free'``: nothing added;
    * ``'rigid'``: ``u_x = u_y = 0`` at ``support_positions`` (slopes free), the
      constrained DOFs are eliminated;
    * ``'springs'``: isotropic undamped springs ``support_stiffness`` [N/m] on
      ``u_x`` and ``u_y`` at ``support_positions``.

    Rigid-body motions left free (translations/tilts not restrained by supports or
    springs, detected exactly in the 4-dimensional rigid subspace with relative
    tolerance ``rigid_tol``) are deflated analytically before the eigen solution,
    so their zero eigenvalues never pollute the spectrum; what remains of them
    (e.g. the nutation of a free spinning rotor, or a damper acting on a rigid
    motion) is kept. ``n_rigid`` is the number of rigid-body motions deflated.
    Non-oscillating (real) eigenvalues are not kept, nor modes with a damping
    ratio >= ``max_damping_ratio`` (default 1: keep every oscillating mode; with
    Kelvin-Voigt internal damping the high shear modes of short elements are
    nearly critically damped, ``eta omega > 2``, and ``max_damping_ratio = 0.9``
    removes them from a Campbell diagram); all of them still count in
    ``growth_rate``.
    Eigenvalues equal within ``degenerate_tol`` (relative) - the double modes of an
    isotropic rotor at rest - are recombined into a backward and a forward
    circular mode (backward first).

    Args:
        model: the rotor.
        speeds: spin speed(s) Omega [rad/s], scalar or (s,).
        supports: 'free', 'rigid' or 'springs'.
        support_positions: axial support positions [m] (nodes).
        support_stiffness: spring stiffness for ``'springs'`` [N/m].
        n_modes: keep only the lowest ``n_modes`` at each speed (all if None).
        rigid_tol: relative tolerance of the rigid-body (null space) detection [-].
        degenerate_tol: relative tolerance for degenerate eigenvalues [-].
        max_damping_ratio: drop modes with ``zeta >= max_damping_ratio`` [-].

    Returns:
        one :class:`ModalResult` per speed, in the order given.
    """
    free, K_add = support_constraints(model, supports, support_positions, support_stiffness)
    S = _whirl_form(model.n_dof, free)
    Nr = free_rigid_motions(model, free, K_add, rigid_tol)
    return tuple(
        _one_speed(
            model,
            float(w),
            free,
            K_add,
            Nr,
            n_modes,
            rigid_tol,
            degenerate_tol,
            max_damping_ratio,
            S,
        )
        for w in np.atleast_1d(np.asarray(speeds, dtype=float))
    )


def critical_speeds(
    results: Sequence[ModalResult],
    whirl: Literal["forward", "backward", "all"] = "forward",
    harmonic: float = 1.0,
) -> np.ndarray:
    """Speeds where a whirl branch crosses the line ``omega = harmonic * Omega``.

    Branch j is the j-th mode (ascending frequency) among those of the requested
    whirl at each speed ('forward' keeps modes classified 'forward'; 'backward'
    keeps 'backward'; 'all' keeps every mode). Each sign change of
    ``omega_j - harmonic * Omega`` between consecutive speeds is located by linear
    interpolation; branches are followed only while they exist at both speeds.

    Args:
        results: :func:`modes` output, at increasing speeds.
        whirl: which modes form the branches.
        harmonic: slope of the excitation line (1 for synchronous unbalance).

    Returns:
        (c,) sorted critical speeds [rad/s].
    """
    speeds = np.array([r.speed for r in results])
    if np.any(np.diff(speeds) <= 0.0):
        raise ValueError("results must be at strictly increasing speeds")

    def branch(r: ModalResult) -> np.ndarray:
        if whirl == "all":
            return r.frequencies
        return r.frequencies[np.array([w == whirl for w in r.whirl], dtype=bool)]

    out: list[float] = []
    for a, b in itertools.pairwise(results):
        fa, fb = branch(a), branch(b)
        n = min(fa.size, fb.size)
        da = fa[:n] - harmonic * a.speed
        db = fb[:n] - harmonic * b.speed
        for j in np.flatnonzero(np.sign(da) * np.sign(db) <= 0.0):
            if da[j] == db[j]:
                continue
            out.append(a.speed - da[j] * (b.speed - a.speed) / (db[j] - da[j]))
    return np.unique(np.array(out))


@dataclass(frozen=True, eq=False)
class CampbellData:
    """Modal results over speeds as rectangular arrays (s speeds, m mode slots).

    Slot j at a speed holds the j-th mode in ascending damped frequency; speeds
    with fewer modes are padded with NaN (and '' for the whirl).

    Attributes:
        speeds: (s,) spin speeds [rad/s].
        frequencies: (s, m) damped natural frequencies [rad/s].
        damping_ratios: (s, m) damping ratios [-].
        log_decrements: (s, m) logarithmic decrements [-].
        whirl: (s, m) object array of 'forward' / 'backward' / 'mixed' / ''.
        growth_rates: (s,) largest real part of all eigenvalues [1/s].
    """

    speeds: np.ndarray
    frequencies: np.ndarray
    damping_ratios: np.ndarray
    log_decrements: np.ndarray
    whirl: np.ndarray
    growth_rates: np.ndarray


def campbell_data(results: Sequence[ModalResult], n_modes: int | None = None) -> CampbellData:
    """Stack :func:`modes` results into arrays for a Campbell / stability diagram.

    Args:
        results: one :class:`ModalResult` per speed.
        n_modes: number of mode slots m (default: the most modes at any speed).
    """
    m = max((r.frequencies.size for r in results), default=0) if n_modes is None else n_modes
    s = len(results)
    freq = np.full((s, m), np.nan)
    zeta = np.full((s, m), np.nan)
    delta = np.full((s, m), np.nan)
    whirl = np.full((s, m), "", dtype=object)
    for i, r in enumerate(results):
        k = min(m, r.frequencies.size)
        freq[i, :k] = r.frequencies[:k]
        zeta[i, :k] = r.damping_ratios[:k]
        delta[i, :k] = r.log_decrements[:k]
        whirl[i, :k] = r.whirl[:k]
    return CampbellData(
        speeds=np.array([r.speed for r in results], dtype=float),
        frequencies=freq,
        damping_ratios=zeta,
        log_decrements=delta,
        whirl=whirl,
        growth_rates=np.array([r.growth_rate for r in results], dtype=float),
    )
