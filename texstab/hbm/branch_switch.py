"""Branch switching at a flip: the period-doubled branch and the criticality of the flip.

At a flip (period doubling) of a ``T``-periodic orbit a Floquet multiplier passes
through ``-1``; its Floquet solution ``y(t + T) = -y(t)`` is ``2T``-periodic and
contains only the *odd* harmonics of the base frequency ``w/2``. Embedded in the
harmonic balance at base frequency ``w/2`` with ``2 Nh`` harmonics (harmonic
``k`` of ``w`` becomes harmonic ``2k`` of ``w/2``: :func:`embed_doubled`), the
primary orbit has only even harmonics, and the doubled problem keeps the
symmetry: its Jacobian at the embedded orbit decouples into even and odd
blocks (odd x even products of harmonics are odd). The even block is the
primary Jacobian; the odd block is singular exactly where a multiplier is
``-1`` (Hill's method at ``w/2``), and its null vector ``phi`` is the harmonic
content of the Floquet eigenvector of the ``-1`` multiplier (checked against
the monodromy eigenvector in ``tests/hbm/test_branch_switch.py``).

The period-doubled branch crosses the embedded primary branch there in a
pitchfork: ``X = X* + a phi + O(a^2)``, ``p - p* = O(a^2)``. It is followed by
pseudo-arclength continuation of the doubled problem from ``(X*, p*)`` along
the tangent ``(phi, 0)`` (:func:`~texstab.hbm.continuation.continue_branch`,
``start_tangent``); the predictor-corrector hyperplane ``phi . (X - X*) = ds``
never meets the primary branch (which has no odd part), so the corrector
cannot fall back onto it. ``+phi`` and ``-phi`` give the same orbit shifted by
``T``.

Criticality (:func:`flip_criticality`): the flip is *supercritical* if the
doubled branch leaves towards the side of ``p`` where the primary orbit is
unstable (there it is born stable, the motion grows continuously from the
orbit), *subcritical* if it leaves towards the side where the primary orbit is
stable (it is born unstable; a finite disturbance can throw the system onto a
distant attractor: hysteresis). The stability of the doubled branch as it
leaves is kept as independent evidence (it agrees with the direction when the
primary has no other multiplier outside the unit circle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from texstab.hbm.continuation import (
    EVALUATION_ERRORS,
    BifurcationPoint,
    Branch,
    Evaluate,
    StabilityFunction,
    continue_branch,
)
from texstab.hbm.fourier import harmonic_orders, n_coefficients


def embed_doubled(harmonics: np.ndarray) -> np.ndarray:
    """Harmonics of base ``w`` rewritten on base ``w/2``: order ``k`` -> ``2k``.

    Parameters
    ----------
    harmonics : ndarray, shape (2Nh+1, n) or (2Nh+1,)
        Layout ``[X0, Xc1, Xs1, ...]`` at base frequency ``w``.

    Returns
    -------
    ndarray, shape (4Nh+1, n) (or (4Nh+1,))
        The same signal on base ``w/2`` with ``2 Nh`` harmonics (odd orders zero).
    """
    h = np.asarray(harmonics, dtype=float)
    nh = (h.shape[0] - 1) // 2
    if h.shape[0] != n_coefficients(nh):
        raise ValueError("harmonics must have 2 Nh + 1 rows")
    out = np.zeros((n_coefficients(2 * nh), *h.shape[1:]))
    out[0] = h[0]
    k = np.arange(1, nh + 1)
    out[4 * k - 1] = h[2 * k - 1]
    out[4 * k] = h[2 * k]
    return out


def odd_mask(n_harmonics: int) -> np.ndarray:
    """Coefficients of odd harmonic order, boolean ``(2Nh+1,)``."""
    return harmonic_orders(n_harmonics) % 2 == 1


@dataclass(frozen=True, eq=False)
class FlipDirection:
    """Null direction of the odd block of the doubled Jacobian at the embedded orbit.

    Attributes
    ----------
    phi : ndarray, shape (4Nh+1, nr)
        Unit vector (2-norm over all entries), odd orders only, sign fixed so that
        its largest entry is positive.
    singular_ratio : float
        ``sigma_min / sigma_max`` of the odd block (small at a flip: the multiplier
        ``-1`` of Hill's method at ``w/2``).
    """

    phi: np.ndarray
    singular_ratio: float


def flip_direction(jacobian: np.ndarray, n_harmonics: int, n_retained: int) -> FlipDirection:
    """Direction of the period-doubled branch from the doubled Jacobian.

    Parameters
    ----------
    jacobian : ndarray, shape ((4Nh+1) nr, (4Nh+1) nr)
        ``dR/dX`` of the doubled problem (base ``w/2``, ``2 Nh`` harmonics) at the
        embedded primary orbit (harmonic-major flattening).
    n_harmonics : int
        ``2 Nh``, the harmonics of the doubled problem.
    n_retained : int
        ``nr``, unknowns per coefficient.
    """
    size = n_coefficients(n_harmonics) * n_retained
    jac = np.asarray(jacobian, dtype=float)
    if jac.shape != (size, size):
        raise ValueError(f"jacobian has shape {jac.shape}, expected ({size}, {size})")
    odd = np.repeat(odd_mask(n_harmonics), n_retained)
    _, sing, vt = np.linalg.svd(jac[np.ix_(odd, odd)])
    v = vt[-1]
    v = v * np.sign(v[np.argmax(np.abs(v))])
    phi = np.zeros(size)
    phi[odd] = v
    return FlipDirection(
        phi=phi.reshape(n_coefficients(n_harmonics), n_retained),
        singular_ratio=float(sing[-1] / sing[0]),
    )


@dataclass(frozen=True, eq=False)
class PeriodDoubling:
    """The period-doubled branch born at a flip and the criticality of the flip.

    Attributes
    ----------
    flip : BifurcationPoint
        The flip on the primary branch (base ``w``).
    branch : Branch
        Doubled branch (base ``w/2``, ``2 Nh`` harmonics, ``X`` harmonic-major
        ``(4Nh+1) nr``), first point the embedded flip orbit.
    direction : float
        ``+1``/``-1``: side of ``p`` (relative to ``flip.p``) towards which the
        doubled branch leaves; ``0`` if it did not leave measurably.
    unstable_side : float
        ``+1``/``-1``: side of ``p`` where the primary orbit has more multipliers
        outside the unit circle (``0`` without stability data).
    criticality : str
        ``'supercritical'``, ``'subcritical'`` or ``'undetermined'``.
    doubled_stable : bool or None
        Stability of the doubled branch at the point used for ``direction``.
    departure_index : int
        That point (index in ``branch``); ``-1`` if none.
    singular_ratio : float
        ``sigma_min / sigma_max`` of the odd block at the flip (see :class:`FlipDirection`).
    primary_stable_side : bool or None
        The primary orbit is stable on the other side of the flip (the flip is a loss
        of stability, not a further multiplier leaving an unstable orbit).
    """

    flip: BifurcationPoint
    branch: Branch
    direction: float
    unstable_side: float
    criticality: str
    doubled_stable: bool | None
    departure_index: int
    singular_ratio: float
    primary_stable_side: bool | None = None

    @property
    def consistent(self) -> bool | None:
        """Stability of the doubled branch agrees with the criticality: stable iff
        supercritical (None if unknown, or if the primary is unstable on both sides,
        where the doubled branch inherits the other unstable multipliers)."""
        if (
            self.doubled_stable is None
            or self.criticality == "undetermined"
            or not self.primary_stable_side
        ):
            return None
        return self.doubled_stable == (self.criticality == "supercritical")


def unstable_side(primary: Branch, flip: BifurcationPoint, crossing_tol: float = 1e-6) -> float:
    """Side of ``p`` (``+1``/``-1``) where the primary orbit is unstable at ``flip``.

    From the two branch points around the flip: the one with more multipliers of
    modulus ``> 1 + crossing_tol``. ``0`` without multipliers or if they tie.
    """
    if primary.multipliers is None:
        return 0.0
    i, j = flip.index, flip.index + 1
    outside = np.count_nonzero(np.abs(primary.multipliers[[i, j]]) > 1.0 + crossing_tol, axis=1)
    if outside[0] == outside[1]:
        return 0.0
    k = i if outside[0] > outside[1] else j
    return float(np.sign(primary.p[k] - flip.p))


def flip_criticality(
    flip: BifurcationPoint, doubled: Branch, side: float, p_tol: float
) -> tuple[float, str, bool | None, int]:
    """Direction of departure, criticality, doubled stability and the point used.

    The doubled branch leaves the harmonic-balance branch point, which differs
    from the Floquet-located ``flip.p`` by the discretisation error of the
    multipliers; its first step lands at ``p_1`` with ``|p_1 - p_flip|`` of that
    order. The departure point is therefore the first doubled point with
    ``|p - p_1| > max(p_tol, |p_1 - p_flip|)``: excursions of the branch within
    that band (including turning points there) are below the resolution of the
    branch point; the direction is the sign of ``p - p_1`` there
    (``p - p* = c a^2`` with ``a`` the odd amplitude), and the stability there is
    beyond the reach of the multipliers' error.
    """
    if doubled.n_points < 2:
        return 0.0, "undetermined", None, -1
    p1 = doubled.p[1]
    threshold = max(p_tol, abs(p1 - flip.p))
    for i in range(2, doubled.n_points):
        dp = doubled.p[i] - p1
        if abs(dp) > threshold:
            direction = float(np.sign(dp))
            stable = None if doubled.stable is None else bool(doubled.stable[i])
            if side == 0:
                return direction, "undetermined", stable, i
            kind = "supercritical" if direction == side else "subcritical"
            return direction, kind, stable, i
    return 0.0, "undetermined", None, -1


def period_doubled_branch(
    primary: Branch,
    flip: BifurcationPoint,
    evaluate: Evaluate,
    n_harmonics: int,
    *,
    stability: StabilityFunction | None = None,
    p_tol: float | None = None,
    crossing_tol: float = 1e-6,
    errors: tuple[type[Exception], ...] = EVALUATION_ERRORS,
    **continuation: object,
) -> PeriodDoubling:
    """Switch to the period-doubled branch at ``flip`` and continue it.

    Parameters
    ----------
    primary : Branch
        The branch on which ``flip`` was located (base ``w``, ``Nh`` harmonics).
    flip : BifurcationPoint
        ``kind == 'flip'``.
    evaluate : callable
        ``evaluate(X, p)`` of the *doubled* problem in the same parameter ``p``
        (base frequency ``w/2``, ``2 Nh`` harmonics, excitation on the doubled
        orders, e.g. :func:`~texstab.hbm.continuation.hbm_frequency_evaluator`
        with ``subharmonic=2``).
    n_harmonics : int
        ``Nh`` of the primary branch.
    stability : callable, optional
        ``stability(X, p)`` of the doubled orbit (period ``2T``).
    p_tol : float, optional
        Smallest ``|p - p_flip|`` that counts as a departure (default: 10 x
        ``flip.tolerance``, at least ``1e-9 |p_flip|``).
    crossing_tol : float
        As in :func:`~texstab.hbm.continuation.continue_branch`.
    **continuation
        Further :func:`~texstab.hbm.continuation.continue_branch` options
        (``ds``, ``ds_max``, ``p_min``, ``p_max``, ``max_points``, ``x_scale``, ...).

    Raises
    ------
    ValueError
        If ``flip`` is not a flip, or the doubled Jacobian cannot be evaluated at it.
    """
    if flip.kind != "flip":
        raise ValueError(f"branch switching needs a flip, got a {flip.kind!r} point")
    h = n_coefficients(n_harmonics)
    x_star = np.asarray(flip.X, dtype=float).reshape(h, -1)
    nr = x_star.shape[1]
    x_emb = embed_doubled(x_star)
    try:
        _, jac, _ = evaluate(x_emb.ravel(), flip.p)
    except errors as err:
        raise ValueError(f"doubled problem cannot be evaluated at the flip: {err}") from err
    direction = flip_direction(jac, 2 * n_harmonics, nr)
    tangent = np.append(direction.phi.ravel(), 0.0)
    x_scale = continuation.pop("x_scale", None)
    if x_scale is None:
        rms = float(np.sqrt(np.mean(x_emb**2)))
        x_scale = rms if rms > 0 else 1.0
    doubled = continue_branch(
        evaluate,
        x_emb.ravel(),
        flip.p,
        stability=stability,
        start_tangent=tangent,
        x_scale=x_scale,
        crossing_tol=crossing_tol,
        errors=errors,
        **continuation,  # type: ignore[arg-type]
    )
    side = unstable_side(primary, flip, crossing_tol)
    tol_p = p_tol if p_tol is not None else max(10.0 * flip.tolerance, 1e-9 * abs(flip.p))
    dirn, kind, stable, index = flip_criticality(flip, doubled, side, tol_p)
    stable_side = None
    if primary.stable is not None and side != 0:
        k = flip.index if np.sign(primary.p[flip.index] - flip.p) != side else flip.index + 1
        stable_side = bool(primary.stable[k])
    return PeriodDoubling(
        flip=flip,
        branch=doubled,
        direction=dirn,
        unstable_side=side,
        criticality=kind,
        doubled_stable=stable,
        departure_index=index,
        singular_ratio=direction.singular_ratio,
        primary_stable_side=stable_side,
    )
