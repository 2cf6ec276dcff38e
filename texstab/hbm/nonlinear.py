"""Interface of the nonlinear forces seen by the harmonic balance, and simple forces.

A nonlinear force acts on ``n`` degrees of freedom (the "nonlinear DOFs") and is
a function of their displacements and velocities only (autonomous). It is
evaluated for all time samples of one period at once::

    f, dfdx, dfdv = force.evaluate(x, v)
    # x, v: (Nt, n); f: (Nt, n); dfdx, dfdv: (Nt, n, n) with dfdx[j, a, b] = df_a/dx_b

The sign convention is that of the equation of motion
``M x'' + C x' + K x = f_ext + f_nl``: ``f_nl`` is the force *applied to* the
structure (a hardening spring returns ``-a x^3``).

A point that cannot be evaluated (film rupture, solid contact, ...) raises
:class:`ForceEvaluationError`; the solvers turn it into a failed result.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


class ForceEvaluationError(RuntimeError):
    """A nonlinear force cannot be evaluated at the requested states.

    Raise it (or a subclass) from :meth:`NonlinearForce.evaluate`; the message
    should say why (e.g. "solid contact: min film 0.3 <= texture amplitude 0.5").
    """


@runtime_checkable
class NonlinearForce(Protocol):
    """Autonomous nonlinear force ``f(x, v)`` on ``n_dofs`` degrees of freedom."""

    n_dofs: int

    def evaluate(self, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Force and its Jacobians at many states.

        Parameters
        ----------
        x, v : ndarray, shape (Nt, n_dofs)
            Displacements [m or rad] and velocities [m/s or rad/s].

        Returns
        -------
        f : ndarray, shape (Nt, n_dofs)
            Force [N or N m].
        dfdx, dfdv : ndarray, shape (Nt, n_dofs, n_dofs)
            ``dfdx[j, a, b] = d f_a / d x_b`` at sample ``j`` (same for ``v``).

        Raises
        ------
        ForceEvaluationError
            If the force is not defined at some of the states.
        """
        ...


def check_force_output(
    f: np.ndarray, dfdx: np.ndarray, dfdv: np.ndarray, n_samples: int, n_dofs: int
) -> None:
    """Raise :class:`ForceEvaluationError` on wrong shapes or non-finite values."""
    expected = ((n_samples, n_dofs), (n_samples, n_dofs, n_dofs), (n_samples, n_dofs, n_dofs))
    for name, arr, shape in zip(("f", "dfdx", "dfdv"), (f, dfdx, dfdv), expected, strict=True):
        if np.shape(arr) != shape:
            raise ForceEvaluationError(
                f"nonlinear force returned {name} of shape {np.shape(arr)}, expected {shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ForceEvaluationError(f"nonlinear force returned non-finite values in {name}")


@dataclass(frozen=True, eq=False)
class CubicSprings:
    """Sum of cubic springs acting on linear combinations of the DOFs.

    Spring ``s`` stretches by ``d_s = b_s . x`` and applies the force
    ``-a_s d_s^3 b_s`` (hardening for ``a_s > 0``). A grounded spring on DOF ``i``
    has ``b_s = e_i``; a spring between DOFs ``i`` and ``j`` has ``b_s = e_i - e_j``.

    Attributes
    ----------
    directions : ndarray, shape (n_springs, n_dofs)
        Rows ``b_s`` (dimensionless).
    coefficients : ndarray, shape (n_springs,)
        ``a_s`` [N/m^3].
    """

    directions: np.ndarray
    coefficients: np.ndarray
    n_dofs: int = field(init=False)

    def __post_init__(self) -> None:
        b = np.atleast_2d(np.asarray(self.directions, dtype=float))
        a = np.atleast_1d(np.asarray(self.coefficients, dtype=float))
        if a.shape != (b.shape[0],):
            raise ValueError(f"{a.shape[0]} coefficients for {b.shape[0]} spring directions")
        object.__setattr__(self, "directions", b)
        object.__setattr__(self, "coefficients", a)
        object.__setattr__(self, "n_dofs", b.shape[1])

    @classmethod
    def grounded(cls, coefficients: np.ndarray | float) -> CubicSprings:
        """One grounded spring per DOF: ``f_i = -a_i x_i^3``; ``coefficients`` shape (n,)."""
        a = np.atleast_1d(np.asarray(coefficients, dtype=float))
        return cls(np.eye(a.size), a)

    def evaluate(self, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`NonlinearForce.evaluate`; ``v`` is unused."""
        b, a = self.directions, self.coefficients
        d = x @ b.T  # (Nt, n_springs)
        f = -(a * d**3) @ b
        dfdx = -np.einsum("ts,si,sj->tij", 3.0 * a * d**2, b, b)
        return f, dfdx, np.zeros_like(dfdx)


@dataclass(frozen=True, eq=False)
class CallableForce:
    """Wrap vectorised callables as a :class:`NonlinearForce`.

    Attributes
    ----------
    function : callable
        ``function(x, v) -> f`` with ``x, v`` of shape ``(Nt, n)`` and ``f`` ``(Nt, n)``.
    n_dofs : int
        ``n``.
    jacobian : callable or None
        ``jacobian(x, v) -> (dfdx, dfdv)`` each ``(Nt, n, n)``. If ``None`` the
        Jacobians are approximated by central differences with relative step
        ``fd_step`` (2 n extra vectorised calls); give the exact one when known.
    fd_step : float
        Relative finite-difference step (absolute floor ``fd_step`` as well).
    """

    function: Callable[[np.ndarray, np.ndarray], np.ndarray]
    n_dofs: int
    jacobian: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None
    fd_step: float = 1e-6

    def evaluate(self, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`NonlinearForce.evaluate`."""
        f = np.asarray(self.function(x, v), dtype=float)
        if self.jacobian is not None:
            dfdx, dfdv = self.jacobian(x, v)
            return f, np.asarray(dfdx, dtype=float), np.asarray(dfdv, dtype=float)
        n_samples, n = x.shape
        dfdx = np.empty((n_samples, n, n))
        dfdv = np.empty((n_samples, n, n))
        for out, base, is_x in ((dfdx, x, True), (dfdv, v, False)):
            for b in range(n):
                h = self.fd_step * np.maximum(1.0, np.abs(base[:, b]))
                step = np.zeros_like(base)
                step[:, b] = h
                if is_x:
                    fp, fm = self.function(x + step, v), self.function(x - step, v)
                else:
                    fp, fm = self.function(x, v + step), self.function(x, v - step)
                out[:, :, b] = (np.asarray(fp) - np.asarray(fm)) / (2.0 * h[:, None])
        return f, dfdx, dfdv


@dataclass(frozen=True, eq=False)
class PolynomialForce:
    """Polynomial force ``f_a = sum_m c_m x^p_m v^q_m`` (monomials in all DOFs).

    Attributes
    ----------
    coefficients : ndarray, shape (n_terms, n_dofs)
        ``coefficients[m, a]``: coefficient of monomial ``m`` in force component ``a``.
    x_exponents, v_exponents : ndarray of int, shape (n_terms, n_dofs)
        Exponents of each DOF's displacement and velocity in monomial ``m``.

    Example: the Van der Pol-type damping ``f = -mu (x^2 - 1) v`` on one DOF is
    ``coefficients=[[-mu], [mu]]``, ``x_exponents=[[2], [0]]``, ``v_exponents=[[1], [1]]``.
    """

    coefficients: np.ndarray
    x_exponents: np.ndarray
    v_exponents: np.ndarray
    n_dofs: int = field(init=False)

    def __post_init__(self) -> None:
        c = np.atleast_2d(np.asarray(self.coefficients, dtype=float))
        px = np.atleast_2d(np.asarray(self.x_exponents, dtype=int))
        pv = np.atleast_2d(np.asarray(self.v_exponents, dtype=int))
        if not (c.shape == px.shape == pv.shape):
            raise ValueError("coefficients and exponents must have the same shape (n_terms, n)")
        if np.any(px < 0) or np.any(pv < 0):
            raise ValueError("exponents must be non-negative integers")
        for name, value in (("coefficients", c), ("x_exponents", px), ("v_exponents", pv)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "n_dofs", c.shape[1])

    def evaluate(self, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :meth:`NonlinearForce.evaluate`."""
        px, pv, c = self.x_exponents, self.v_exponents, self.coefficients
        xp = x[:, None, :] ** px[None]  # (Nt, terms, n)
        vp = v[:, None, :] ** pv[None]
        factors = xp * vp
        mono = np.prod(factors, axis=2)  # (Nt, terms)
        f = mono @ c
        # d mono / d x_b = p_b x_b^(p_b - 1) * prod_{others}
        dxp = np.where(px[None] > 0, px[None] * x[:, None, :] ** np.maximum(px[None] - 1, 0), 0.0)
        dvp = np.where(pv[None] > 0, pv[None] * v[:, None, :] ** np.maximum(pv[None] - 1, 0), 0.0)
        n = self.n_dofs
        dmx = np.empty_like(factors)
        dmv = np.empty_like(factors)
        for b in range(n):
            others = np.prod(np.delete(factors, b, axis=2), axis=2)
            dmx[:, :, b] = dxp[:, :, b] * vp[:, :, b] * others
            dmv[:, :, b] = xp[:, :, b] * dvp[:, :, b] * others
        dfdx = np.einsum("tmb,ma->tab", dmx, c)
        dfdv = np.einsum("tmb,ma->tab", dmv, c)
        return f, dfdx, dfdv
