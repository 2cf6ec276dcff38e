"""Alternating frequency-time (AFT) evaluation of a nonlinear force and its Jacobian.

Route: harmonics ``X`` (2Nh+1, n) -> samples ``x = E X``, ``v = w E nabla X``
(Nt, n) -> ``f, df/dx, df/dv`` at the samples -> force harmonics ``F = A f``.

The exact Jacobian follows the same route. With the unknowns flattened
harmonic-major (``X.ravel()``, index ``h * n + a`` for coefficient ``h`` of DOF
``a``) ::

    dF[h, a] / dX[g, b] = sum_j A[h, j] ( dfdx[j, a, b] E[g, j]
                                        + w dfdv[j, a, b] (E nabla)[j, g] )

which is evaluated as one matrix product ``A @ (...)`` over the samples, with no
Python loop. The derivative with respect to the base frequency at fixed
harmonics, ``dF/dw = A (dfdv * (E nabla X))``, is returned as well (continuation
in frequency needs it).

Forces with memory (:class:`PeriodicForce`, ``has_memory = True``: e.g. a
mass-conserving film, whose state is carried from sample to sample) return the
force of the *periodic* solution along the sampled motion and Jacobians dense in
time, ``dfdx[k, a, j, b] = d f_a(t_k) / d x_b(t_j)``; then ::

    dF[h, a] / dX[g, b] = sum_k A[h, k] sum_j ( dfdx[k, a, j, b] E[j, g]
                                              + w dfdv[k, a, j, b] (E nabla)[j, g] )

and ``dF/dw`` gains the term of the period ``T = 2 pi / w`` at fixed samples,
``A (df/dT) dT/dw``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from texstab.hbm.fourier import FourierBasis
from texstab.hbm.nonlinear import ForceEvaluationError, NonlinearForce, check_force_output


@runtime_checkable
class PeriodicForce(Protocol):
    """A nonlinear force with memory on ``n_dofs`` DOFs (``has_memory = True``).

    ``evaluate_periodic(x, v, period)`` takes the samples ``x, v`` (Nt, n) of one period
    of duration ``period`` [s] (``t_j = j period / Nt``) and returns the force of the
    periodic solution at the samples ``f`` (Nt, n), its Jacobians dense in time
    ``dfdx, dfdv`` (Nt, n, Nt, n) (``[k, a, j, b] = d f_a(t_k) / d x_b(t_j)``) and
    ``dfdperiod`` (Nt, n), the derivative w.r.t. the period at fixed samples. Raises
    :class:`ForceEvaluationError` where the force cannot be evaluated.
    """

    n_dofs: int
    has_memory: bool

    def evaluate_periodic(
        self, x: np.ndarray, v: np.ndarray, period: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True, eq=False)
class AFTResult:
    """Force harmonics and their derivatives.

    Attributes
    ----------
    force : ndarray, shape (2Nh+1, n)
        Harmonics of the nonlinear force [N].
    jacobian : ndarray, shape ((2Nh+1) n, (2Nh+1) n)
        ``d force.ravel() / d X.ravel()`` (harmonic-major flattening) [N/m].
    d_force_dw : ndarray, shape (2Nh+1, n)
        ``d force / d w`` at fixed harmonics [N s/rad].
    """

    force: np.ndarray
    jacobian: np.ndarray
    d_force_dw: np.ndarray


def sample_states(
    basis: FourierBasis, harmonics: np.ndarray, w: float
) -> tuple[np.ndarray, np.ndarray]:
    """Displacements and velocities at the samples, each ``(Nt, n)``.

    ``harmonics`` has shape ``(2Nh+1, n)``; ``w`` is the base angular frequency [rad/s].
    """
    return basis.to_time(harmonics), basis.to_time_derivative(harmonics, w)


def time_jacobian_to_harmonic(
    basis: FourierBasis, dfdx: np.ndarray, dfdv: np.ndarray, w: float
) -> np.ndarray:
    """Harmonic-domain Jacobian from time-domain Jacobians at the samples.

    Parameters
    ----------
    basis : FourierBasis
    dfdx, dfdv : ndarray, shape (Nt, n, n)
    w : float
        Base angular frequency [rad/s].

    Returns
    -------
    ndarray, shape ((2Nh+1) n, (2Nh+1) n)
        Harmonic-major flattening on both sides.
    """
    n_samples, n, _ = dfdx.shape
    h = basis.n_coefficients
    e = basis.synthesis  # (Nt, H)
    ed = basis.synthesis_derivative * w  # (Nt, H)
    # B[j, a, b, g] = dfdx[j,a,b] E[j,g] + dfdv[j,a,b] w Enabla[j,g]
    b = dfdx[:, :, :, None] * e[:, None, None, :] + dfdv[:, :, :, None] * ed[:, None, None, :]
    jac = basis.analysis @ b.reshape(n_samples, -1)  # (H, n*n*H): [h, a, b, g]
    jac = jac.reshape(h, n, n, h).transpose(0, 1, 3, 2)  # [h, a, g, b]
    return jac.reshape(h * n, h * n)


def periodic_time_jacobian_to_harmonic(
    basis: FourierBasis, dfdx: np.ndarray, dfdv: np.ndarray, w: float
) -> np.ndarray:
    """Harmonic-domain Jacobian from Jacobians dense in time (forces with memory).

    ``dfdx``, ``dfdv`` (Nt, n, Nt, n) with ``[k, a, j, b] = d f_a(t_k) / d x_b(t_j)``;
    returns ((2Nh+1) n, (2Nh+1) n), harmonic-major flattening on both sides.
    """
    n_samples, n = dfdx.shape[:2]
    h = basis.n_coefficients
    e = basis.synthesis  # (Nt, H)
    ed = basis.synthesis_derivative * w
    # B[k, a, b, g] = sum_j dfdx[k,a,j,b] E[j,g] + dfdv[k,a,j,b] w Enabla[j,g]
    b = np.einsum("kajb,jg->kabg", dfdx, e) + np.einsum("kajb,jg->kabg", dfdv, ed)
    jac = basis.analysis @ b.reshape(n_samples, -1)  # (H, n*n*H): [h, a, b, g]
    jac = jac.reshape(h, n, n, h).transpose(0, 1, 3, 2)  # [h, a, g, b]
    return jac.reshape(h * n, h * n)


def _evaluate_with_memory(
    basis: FourierBasis, harmonics: np.ndarray, w: float, force: PeriodicForce
) -> AFTResult:
    x, v = sample_states(basis, harmonics, w)
    nt, n = x.shape
    period = 2.0 * np.pi / w
    f, dfdx, dfdv, dfdp = force.evaluate_periodic(x, v, period)
    expected = ((nt, n), (nt, n, nt, n), (nt, n, nt, n), (nt, n))
    for name, arr, shape in zip(
        ("f", "dfdx", "dfdv", "dfdperiod"), (f, dfdx, dfdv, dfdp), expected, strict=True
    ):
        if np.shape(arr) != shape:
            raise ForceEvaluationError(
                f"force with memory returned {name} of shape {np.shape(arr)}, expected {shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ForceEvaluationError(f"force with memory returned non-finite values in {name}")
    jac = periodic_time_jacobian_to_harmonic(basis, dfdx, dfdv, w)
    dvdw = basis.to_time_derivative(harmonics, 1.0)  # (Nt, n)
    dfdw = np.einsum("kajb,jb->ka", dfdv, dvdw) + dfdp * (-period / w)
    return AFTResult(force=basis.to_harmonics(f), jacobian=jac, d_force_dw=basis.to_harmonics(dfdw))


def aft(basis: FourierBasis, harmonics: np.ndarray, w: float, force: NonlinearForce) -> AFTResult:
    """Force harmonics and exact Jacobian by AFT.

    Parameters
    ----------
    basis : FourierBasis
        ``Nh`` harmonics, ``Nt`` samples.
    harmonics : ndarray, shape (2Nh+1, n)
        Harmonics of the displacements of the nonlinear DOFs [m].
    w : float
        Base angular frequency [rad/s].
    force : NonlinearForce
        With ``force.n_dofs == n``; a :class:`PeriodicForce` with ``has_memory`` true
        is evaluated along the periodic motion (dense-in-time Jacobians).

    Returns
    -------
    AFTResult

    Raises
    ------
    ForceEvaluationError
        From the force, or if it returns non-finite values or wrong shapes.
    """
    harmonics = np.asarray(harmonics, dtype=float)
    n = harmonics.shape[1]
    if force.n_dofs != n:
        raise ValueError(f"force acts on {force.n_dofs} DOFs, harmonics given for {n}")
    if getattr(force, "has_memory", False):
        return _evaluate_with_memory(basis, harmonics, w, force)  # type: ignore[arg-type]
    x, v = sample_states(basis, harmonics, w)
    f, dfdx, dfdv = force.evaluate(x, v)
    check_force_output(f, dfdx, dfdv, basis.n_samples, n)
    fh = basis.to_harmonics(f)
    jac = time_jacobian_to_harmonic(basis, dfdx, dfdv, w)
    dvdw = basis.to_time_derivative(harmonics, 1.0)  # (Nt, n)
    dfdw = basis.to_harmonics(np.einsum("jab,jb->ja", dfdv, dvdw))
    return AFTResult(force=fh, jacobian=jac, d_force_dw=dfdw)
