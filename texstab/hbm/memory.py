"""Nonlinear forces with memory: AFT with time-coupled Jacobians and hybrid Floquet.

A force with memory carries an internal state ``y`` (dimension ``m``; for a
mass-conserving film, the void fraction of every film node) that is advanced once
per time sample by an implicit step.  Over one period sampled at ``t_j = j T / Nt``
the periodic force is::

    f_j = F(y_{j-1}, x_j, v_j),     y_j = Y(y_{j-1}, x_j, v_j),     y_{-1} = y_{Nt-1},

so the force at sample ``j`` depends on the motion at *earlier* samples too: the
Jacobian of the sampled forces with respect to the sampled motion is dense in
time, ``dfdx[j, a, k, b] = d f_{j,a} / d x_{k,b}``.  The harmonic balance needs
only its action on the harmonic motions (:func:`aft_memory`: ``(2Nh+1) n``
directions, each a harmonic of one DOF with its consistent velocity, plus the
frequency's, instead of the ``2 Nt n`` sample directions of the dense Jacobian:
for a film, ``K`` tangent columns per step instead of ``8 Nt``); the Floquet analysis needs the
per-step linearisation (:class:`StepLinearization`) to build the monodromy of the
*hybrid* linearised system: the structure's state ``z = [dx, dx']`` evolves
continuously, the force's state ``dy`` jumps at the samples
(:func:`monodromy_memory`).

Protocol (:class:`MemoryForce`)::

    out = force.evaluate_periodic(x, v, w, (dx, dv))
                         # x, v: (Nt, n); w: base frequency; dx, dv: (Nt, n, K)
                         # K directions of the sampled motion (or None)
    out.force            # (Nt, n)             f_j
    out.dfdd             # (Nt, n, K)          sum_k d f_j/d x_k dx_k + d f_j/d v_k dv_k
                         #                     along each direction (None without them)
    out.dfdw             # (Nt, n) or None     d f_j / d w at fixed samples x, v
                         #                     (the step length is T / Nt); None
                         #                     if the force cannot give it
    out.steps            # StepLinearization   for Floquet

With the identity directions (:func:`sample_directions`) ``dfdd`` is the dense
Jacobian ``[dfdx | dfdv]``.

This module is generic: it knows no bearing.  :class:`LinearLag` is the simplest
force with memory (a first-order lag discretised by backward Euler at the samples);
its periodic response and multipliers have closed forms, which the tests use.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
import scipy.linalg as sla

from texstab.hbm.aft import AFTResult, sample_states
from texstab.hbm.floquet import FloquetResult, floquet_result, state_matrix_constant
from texstab.hbm.fourier import FourierBasis, nabla_matrix, sample_phases, synthesis_matrix
from texstab.hbm.nonlinear import ForceEvaluationError
from texstab.hbm.system import LinearSystem


@dataclass(frozen=True, eq=False)
class StepLinearization:
    """Linearisation of the per-sample step about a periodic orbit (dense form).

    At sample ``j``::

        df_j = fx[j] dx_j + fv[j] dv_j + fy[j] dy_{j-1}
        dy_j = yx[j] dx_j + yv[j] dv_j + yy[j] dy_{j-1}

    Attributes
    ----------
    fx, fv : ndarray, shape (Nt, n, n)
        Instantaneous force Jacobians at fixed previous state.
    fy : ndarray, shape (Nt, n, m)
    yx, yv : ndarray, shape (Nt, m, n)
    yy : ndarray, shape (Nt, m, m)

    A force with a large state (a film) may provide any object with the same
    attributes ``n_samples``, ``n_dofs``, ``n_states`` and the methods
    :meth:`instantaneous`, :meth:`memory_force` and :meth:`advance` (matrix-free:
    e.g. back-substitutions on the film's factorised step matrices); the dense
    arrays are needed only by this class.
    """

    fx: np.ndarray
    fv: np.ndarray
    fy: np.ndarray
    yx: np.ndarray
    yv: np.ndarray
    yy: np.ndarray

    @property
    def n_samples(self) -> int:
        return int(self.fx.shape[0])

    @property
    def n_dofs(self) -> int:
        return int(self.fx.shape[1])

    @property
    def n_states(self) -> int:
        return int(self.yy.shape[1])

    def instantaneous(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """``fx[j], fv[j]`` (n, n): the force Jacobians at a fixed previous state."""
        return self.fx[j], self.fv[j]

    def memory_force(self, j: int, dy: np.ndarray) -> np.ndarray:
        """``fy[j] dy`` (n, k) for a column block ``dy`` (m, k) of previous states."""
        return self.fy[j] @ dy

    def advance(self, j: int, dx: np.ndarray, dv: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """``yx[j] dx + yv[j] dv + yy[j] dy`` (m, k) for column blocks ``dx, dv`` (n, k)."""
        return self.yx[j] @ dx + self.yv[j] @ dv + self.yy[j] @ dy


@dataclass(frozen=True, eq=False)
class PeriodicEvaluation:
    """A force with memory evaluated on a periodic sampled motion (see module doc)."""

    force: np.ndarray
    dfdd: np.ndarray | None
    dfdw: np.ndarray | None
    steps: StepLinearization


def sample_directions(n_samples: int, n_dofs: int) -> tuple[np.ndarray, np.ndarray]:
    """Identity directions ``(dx, dv)`` (Nt, n, 2 Nt n): the unit perturbations of every
    sampled displacement (columns ``k n + b``), then of every sampled velocity
    (``Nt n + k n + b``); ``dfdd`` along them is ``[dfdx | dfdv]`` flattened."""
    m = n_samples * n_dofs
    eye = np.eye(m).reshape(n_samples, n_dofs, m)
    zero = np.zeros_like(eye)
    return np.concatenate([eye, zero], axis=2), np.concatenate([zero, eye], axis=2)


def harmonic_directions(
    basis: FourierBasis, harmonics: np.ndarray, w: float
) -> tuple[np.ndarray, np.ndarray]:
    """Directions ``(dx, dv)`` (Nt, n, (2Nh+1) n + 1) of the harmonic balance: column
    ``g n + b`` is harmonic ``g`` of DOF ``b`` (``dx = E[:, g]``, ``dv = w (E nabla)[:, g]``),
    the last one the base frequency at fixed harmonics (``dv = dv/dw``)."""
    nt, h = basis.synthesis.shape
    n = harmonics.shape[1]
    eye = np.eye(n)
    dx = np.zeros((nt, n, h * n + 1))
    dv = np.zeros((nt, n, h * n + 1))
    dx[:, :, : h * n] = np.einsum("kg,bc->kbgc", basis.synthesis, eye).reshape(nt, n, h * n)
    dv[:, :, : h * n] = np.einsum(
        "kg,bc->kbgc", w * basis.synthesis_derivative, eye
    ).reshape(nt, n, h * n)
    dv[:, :, -1] = basis.to_time_derivative(harmonics, 1.0)
    return dx, dv


@runtime_checkable
class MemoryForce(Protocol):
    """A force on ``n_dofs`` DOFs with an internal state of ``n_states`` components."""

    n_dofs: int
    n_states: int

    def evaluate_periodic(
        self,
        x: np.ndarray,
        v: np.ndarray,
        w: float,
        directions: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> PeriodicEvaluation:
        """Periodic force at the samples ``x, v`` (Nt, n) of a motion of base frequency
        ``w``, with its exact derivatives along ``directions`` (``dfdd``) if given.

        Raises
        ------
        ForceEvaluationError
            If the force is not defined on the motion.
        """
        ...


def check_periodic_output(
    out: PeriodicEvaluation, n_samples: int, n_dofs: int, n_directions: int | None = None
) -> None:
    """Raise :class:`ForceEvaluationError` on wrong shapes or non-finite values
    (``dfdd`` is required with ``n_directions``)."""
    nt, n = n_samples, n_dofs
    expected = {"force": (nt, n), "dfdw": (nt, n)}
    if n_directions is not None:
        expected["dfdd"] = (nt, n, n_directions)
    for name, shape in expected.items():
        arr = getattr(out, name)
        if arr is None and name == "dfdw":
            continue
        if np.shape(arr) != shape:
            raise ForceEvaluationError(
                f"memory force returned {name} of shape {np.shape(arr)}, expected {shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ForceEvaluationError(f"memory force returned non-finite values in {name}")


def aft_memory(
    basis: FourierBasis, harmonics: np.ndarray, w: float, force: MemoryForce
) -> AFTResult:
    """Force harmonics of a force with memory, their exact Jacobian and ``dF/dw``.

    Same contract as :func:`texstab.hbm.aft.aft`; ``d_force_dw`` includes the
    dependence through the velocities and the explicit one through the step
    length ``T / Nt`` (``out.dfdw``); it is ``None`` when the force cannot give the
    explicit part (then nothing that needs ``dR/dw`` may use the result).
    """
    harmonics = np.asarray(harmonics, dtype=float)
    n = harmonics.shape[1]
    if force.n_dofs != n:
        raise ValueError(f"force acts on {force.n_dofs} DOFs, harmonics given for {n}")
    x, v = sample_states(basis, harmonics, w)
    dirs = harmonic_directions(basis, harmonics, w)
    out = force.evaluate_periodic(x, v, w, dirs)
    k = dirs[0].shape[2]
    check_periodic_output(out, basis.n_samples, n, k)
    assert out.dfdd is not None
    h = basis.n_coefficients
    # rows (h, a) and columns (g, b), harmonic-major
    jac = (basis.analysis @ out.dfdd[:, :, :-1].reshape(basis.n_samples, -1)).reshape(h * n, k - 1)
    d_force_dw = None
    if out.dfdw is not None:
        d_force_dw = basis.to_harmonics(out.dfdd[:, :, -1] + out.dfdw)
    return AFTResult(force=basis.to_harmonics(out.force), jacobian=jac, d_force_dw=d_force_dw)


def _exp_and_integral_batch(
    a: np.ndarray, t: float, b: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(expm(a_j t), int_0^t expm(a_j s) ds b)`` of every matrix of the stack ``a``
    (k, d, d) and the input matrix ``b`` (d, c), in one batched expm, by
    ``expm([[a, b], [0, 0]] t) = [[expm(a t), int_0^t expm(a s) ds b], [0, I]]``."""
    k, d, _ = a.shape
    c = b.shape[1]
    big = np.zeros((k, d + c, d + c))
    big[:, :d, :d] = a * t
    big[:, :d, d:] = b * t
    e = sla.expm(big)
    return [(e[i, :d, :d], e[i, :d, d:]) for i in range(k)]


class HybridMonodromy:
    """The linearised one-period map of the hybrid system, state ``[dx, dx', dy]``.

    Sample ``j`` is the midpoint of its interval ``[t_j - dt/2, t_j + dt/2]`` (as in
    :func:`texstab.hbm.floquet.monodromy_exponential`).  Over that interval the
    force is ``fx[j] dx + fv[j] dv + fy[j] dy_{j-1}`` with ``dy_{j-1}`` held, so the
    structure's state is propagated exactly by the exponential of its state matrix
    and the integral of it applied to the constant memory force; the state jumps to
    ``dy_j`` using the motion at the midpoint ``t_j``.  Without memory (``m = 0``)
    this is the exponential midpoint product.  Second order in ``dt`` for the
    structure; the memory's own order is that of its step (backward Euler: first).

    The per-step exponentials (``4 Nt`` matrices of the structure's size ``2N``) are
    computed once; :meth:`apply` maps column blocks, so the dominant multipliers of
    a large memory (a film's void fractions) come from an Arnoldi iteration on the
    action without forming the ``(2N + m)^2`` matrix.
    """

    def __init__(
        self, system: LinearSystem, nl_dofs: np.ndarray, steps: StepLinearization, period: float
    ) -> None:
        nl = np.asarray(nl_dofs, dtype=int).ravel()
        if steps.n_dofs != nl.size:
            raise ValueError(
                f"step linearisation on {steps.n_dofs} DOFs, {nl.size} nl_dofs given"
            )
        self.steps, self.nl, self.period = steps, nl, float(period)
        self.n = system.n_dofs
        self.size = 2 * self.n + steps.n_states
        a0, minv = state_matrix_constant(system)
        self._m_nl = minv[:, nl]
        dt = self.period / steps.n_samples
        mats = []
        for j in range(steps.n_samples):
            fx, fv = steps.instantaneous(j)
            a = a0.copy()
            a[self.n :, nl] += self._m_nl @ fx
            a[self.n :, self.n + nl] += self._m_nl @ fv
            mats.append(a)
        # the memory force enters as g = [0; M^-1 f_nl]: only the integral applied to
        # that input, int_0^t expm(a s) ds [0; M^-1 P_nl] (2N, n_nl), is needed
        g_in = np.zeros((2 * self.n, nl.size))
        g_in[self.n :] = self._m_nl
        self._exps = []
        for half in _exp_and_integral_batch(np.array(mats), 0.5 * dt, g_in):
            # the full step is the half step twice: expm(a dt) = expm(a dt/2)^2 and
            # int_0^dt = (I + expm(a dt/2)) int_0^dt/2
            full = (half[0] @ half[0], half[1] + half[0] @ half[1])
            self._exps.append((half, full))

    def apply(self, block: np.ndarray) -> np.ndarray:
        """Image of the columns of ``block`` (2N + m, k) after one period."""
        n, nl, steps = self.n, self.nl, self.steps
        block = np.asarray(block, dtype=float)
        z, y = block[: 2 * n], block[2 * n :]
        for j, ((e_half, i_half), (e_full, i_full)) in enumerate(self._exps):
            f = steps.memory_force(j, y)  # held over the interval
            z_mid = e_half @ z + i_half @ f
            y = steps.advance(j, z_mid[nl], z_mid[n + nl], y)
            z = e_full @ z + i_full @ f
        return np.vstack([z, y])

    @property
    def support(self) -> np.ndarray:
        """Indices of the full state ``[dx, dx', dy]`` that can be nonzero at the
        period's start: all of ``z`` and the memory's ``steps.support()`` if it has one
        (a film's void lives on its ruptured nodes only), else all of ``dy``."""
        mem = getattr(self.steps, "support", None)
        idx = np.arange(self.steps.n_states) if mem is None else np.asarray(mem(), dtype=int)
        return np.concatenate([np.arange(2 * self.n), 2 * self.n + idx])

    def _restricted_apply(self, block: np.ndarray) -> np.ndarray:
        sup = self.support
        full = np.zeros((self.size, block.shape[1]))
        full[sup] = block
        return self.apply(full)[sup]

    def matrix(self) -> np.ndarray:
        """The monodromy over ``[-dt/2, T - dt/2]`` on :attr:`support` (square)."""
        return self._restricted_apply(np.eye(self.support.size))

    def multipliers(self, count: int | None = None) -> np.ndarray:
        """Multipliers by decreasing modulus: all (dense), or the ``count`` dominant ones.

        With ``count`` the matrix is never formed: ARPACK on :meth:`apply` (needs
        ``count < size - 1``).
        """
        size = self.support.size
        if count is None or count >= size - 1:
            mu = np.linalg.eigvals(self.matrix())
        else:
            from scipy.sparse.linalg import LinearOperator, eigs

            op = LinearOperator(
                (size, size),
                matvec=lambda v: self._restricted_apply(v.reshape(-1, 1)).ravel(),
                matmat=self._restricted_apply,
                dtype=float,
            )
            mu = eigs(op, k=count, which="LM", return_eigenvectors=False, tol=1e-12)
        return mu[np.argsort(-np.abs(mu), kind="stable")]


def monodromy_memory(
    system: LinearSystem,
    nl_dofs: np.ndarray,
    steps: StepLinearization,
    period: float,
) -> np.ndarray:
    """Monodromy of the hybrid linearised system (:class:`HybridMonodromy`), on its support.

    ``(2N + m, 2N + m)`` unless the memory restricts its state (``steps.support``).
    """
    return HybridMonodromy(system, nl_dofs, steps, period).matrix()


def floquet_memory(
    system: LinearSystem,
    force: MemoryForce,
    nl_dofs: np.ndarray,
    harmonics_nl: np.ndarray,
    w: float,
    n_samples: int,
    *,
    count: int | None = None,
    tol: float = 1e-6,
    imag_tol: float = 1e-6,
) -> FloquetResult:
    """Floquet multipliers of a harmonic-balance orbit of a system with a memory force.

    The force's state is discretised at ``n_samples`` steps per period, so the
    multipliers are those of the hybrid system of :func:`monodromy_memory` at that
    step; the structure's ``2N`` and the force's ``m`` multipliers come together,
    sorted by decreasing modulus, classified as in
    :func:`texstab.hbm.floquet.classify_multipliers`.  ``count``: only that many
    dominant multipliers, by Arnoldi on the matrix-free map (``monodromy`` is then
    ``None``); enough for the stability verdict, which depends on the largest.

    Returns
    -------
    FloquetResult
        ``monodromy`` on the support of the state (:attr:`HybridMonodromy.support`),
        or ``None`` with ``count``.
    """
    harmonics_nl = np.atleast_2d(np.asarray(harmonics_nl, dtype=float))
    nh = (harmonics_nl.shape[0] - 1) // 2
    e = synthesis_matrix(nh, sample_phases(n_samples))
    x = e @ harmonics_nl
    v = w * (e @ nabla_matrix(nh)) @ harmonics_nl
    out = force.evaluate_periodic(x, v, w)
    check_periodic_output(out, n_samples, harmonics_nl.shape[1])
    period = 2.0 * np.pi / w
    hybrid = HybridMonodromy(system, nl_dofs, out.steps, period)
    phi = hybrid.matrix() if count is None else None
    mu = np.linalg.eigvals(phi) if phi is not None else hybrid.multipliers(count)
    return floquet_result(mu, phi, period, n_samples, tol=tol, imag_tol=imag_tol)


@dataclass(frozen=True, eq=False)
class LinearLag:
    """A first-order lag force, the simplest force with memory.

    ``y' = -a y + b x``, ``f = c y`` on ``n`` DOFs with ``n`` states (``a`` (n,) rates
    [1/s], ``b`` (n, n) [1/s per m], ``c`` (n, n) [N]); time-discretised by backward
    Euler at the samples (step ``dt = 2 pi / (w Nt)``)::

        y_j = (y_{j-1} + dt b x_j) / (1 + a dt),     f_j = c y_j.

    The periodic solution of the discrete recursion is exact in closed form; as
    ``Nt`` grows the harmonic response tends to ``c (i k w + a)^-1 b`` (first order).
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    n_dofs: int = field(init=False)
    n_states: int = field(init=False)

    def __post_init__(self) -> None:
        a = np.atleast_1d(np.asarray(self.a, dtype=float))
        b = np.atleast_2d(np.asarray(self.b, dtype=float))
        c = np.atleast_2d(np.asarray(self.c, dtype=float))
        if b.shape != (a.size, a.size) or c.shape != (a.size, a.size):
            raise ValueError("a (n,), b (n, n) and c (n, n) must agree")
        if np.any(a <= 0):
            raise ValueError("lag rates a must be positive")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "n_dofs", a.size)
        object.__setattr__(self, "n_states", a.size)

    def evaluate_periodic(
        self,
        x: np.ndarray,
        v: np.ndarray,
        w: float,
        directions: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> PeriodicEvaluation:
        """See :class:`MemoryForce`."""
        nt, n = x.shape
        dt = 2.0 * np.pi / (w * nt)
        d = 1.0 / (1.0 + self.a * dt)  # (n,)
        # periodic recursion y_j = d (y_{j-1} + dt b x_j): y = G (dt b x) with the
        # circulant G_{jk} = diag(d^(j-k mod Nt + 1)) / (1 - d^Nt)
        lag = (np.arange(nt)[:, None] - np.arange(nt)[None, :]) % nt  # (Nt, Nt)
        gains = d[None, None, :] ** (lag[:, :, None] + 1) / (1.0 - d**nt)  # (Nt, Nt, n)
        u = dt * x @ self.b.T  # (Nt, n)
        y = np.einsum("jki,ki->ji", gains, u)
        force = y @ self.c.T
        # d f_j / d x_k = c diag(gains[j, k]) dt b
        dfdx = dt * np.einsum("ai,jki,ib->jakb", self.c, gains, self.b)
        dfdd = None
        if directions is not None:  # the force does not depend on v
            dfdd = np.einsum("jakb,kbd->jad", dfdx, np.asarray(directions[0], dtype=float))
        # explicit dependence on w through dt (and d): by the exact derivative of the
        # recursion y_j = d (y_{j-1} + dt b x_j) with dt' = -dt / w, d' = -a d^2 dt'
        ddt = -dt / w
        dd = -self.a * d**2 * ddt
        # differentiate y_j - d y_{j-1} = d dt u'_j with u' = b x:
        #   dy_j - d dy_{j-1} = dd y_{j-1} + (dd dt + d ddt) u'_j
        y_prev = np.roll(y, 1, axis=0)
        rhs = dd * y_prev + (dd * dt + d * ddt) * (x @ self.b.T)
        dy = np.einsum("jki,ki->ji", gains / d[None, None, :], rhs)
        dfdw = dy @ self.c.T
        eye_n = np.broadcast_to(np.eye(n), (nt, n, n))
        zeros = np.zeros((nt, n, n))
        steps = StepLinearization(
            fx=np.broadcast_to(self.c @ (dt * d[:, None] * self.b), (nt, n, n)).copy(),
            fv=zeros,
            fy=np.broadcast_to(self.c * d[None, :], (nt, n, n)).copy(),
            yx=np.broadcast_to(dt * d[:, None] * self.b, (nt, n, n)).copy(),
            yv=zeros.copy(),
            yy=(eye_n * d[None, None, :]).copy(),
        )
        return PeriodicEvaluation(force=force, dfdd=dfdd, dfdw=dfdw, steps=steps)
