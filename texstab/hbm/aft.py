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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from texstab.hbm.fourier import FourierBasis
from texstab.hbm.nonlinear import NonlinearForce, check_force_output


@dataclass(frozen=True, eq=False)
class AFTResult:
    """Force harmonics and their derivatives.

    Attributes
    ----------
    force : ndarray, shape (2Nh+1, n)
        Harmonics of the nonlinear force [N].
    jacobian : ndarray, shape ((2Nh+1) n, (2Nh+1) n)
        ``d force.ravel() / d X.ravel()`` (harmonic-major flattening) [N/m].
    d_force_dw : ndarray, shape (2Nh+1, n), or None
        ``d force / d w`` at fixed harmonics [N s/rad]; ``None`` for a force with
        memory that cannot give its explicit dependence on the period.
    """

    force: np.ndarray
    jacobian: np.ndarray
    d_force_dw: np.ndarray | None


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
    force : NonlinearForce or texstab.hbm.memory.MemoryForce
        With ``force.n_dofs == n``; a force with memory (``evaluate_periodic``) is
        evaluated by :func:`texstab.hbm.memory.aft_memory`.

    Returns
    -------
    AFTResult

    Raises
    ------
    ForceEvaluationError
        From the force, or if it returns non-finite values or wrong shapes.
    """
    if hasattr(force, "evaluate_periodic"):  # a force with memory (texstab.hbm.memory)
        from texstab.hbm.memory import aft_memory

        return aft_memory(basis, harmonics, w, force)  # type: ignore[arg-type]
    harmonics = np.asarray(harmonics, dtype=float)
    n = harmonics.shape[1]
    if force.n_dofs != n:
        raise ValueError(f"force acts on {force.n_dofs} DOFs, harmonics given for {n}")
    x, v = sample_states(basis, harmonics, w)
    f, dfdx, dfdv = force.evaluate(x, v)
    check_force_output(f, dfdx, dfdv, basis.n_samples, n)
    fh = basis.to_harmonics(f)
    jac = time_jacobian_to_harmonic(basis, dfdx, dfdv, w)
    dvdw = basis.to_time_derivative(harmonics, 1.0)  # (Nt, n)
    dfdw = basis.to_harmonics(np.einsum("jab,jb->ja", dfdv, dvdw))
    return AFTResult(force=fh, jacobian=jac, d_force_dw=dfdw)
