"""One hydrodynamic journal bearing: film solve, generalised forces and exact Jacobians.

Conventions (dimensional in, dimensional out):

* journal state at the bearing centre ``q = (u_x, u_y, s_x, s_y)`` (m, m, rad, rad; ``s``
  the slopes du/dz) and ``qdot`` (m/s, m/s, rad/s, rad/s);
* eccentricity at ``zeta = z/L``: ``e_x = (u_x + zeta L s_x) / C`` (same in y);
* generalised force conjugate to ``q``: ``F = (F_x, F_y, M_sx, M_sy)`` (N, N, N m, N m)
  with ``F_x = -P R L int int pbar cos(theta) dtheta dzeta`` and
  ``M_sx = -P R L int int pbar cos(theta) zeta L dtheta dzeta`` (same with sin for y),
  ``P = 12 mu |Omega| (R/C)^2``;
* the journal spins about +z (from x towards y) for ``Omega > 0``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.film.flow_factors import Texture
from texstab.film.mesh import FilmMesh
from texstab.film.reynolds import FaceCoefficients, FaceOperator, coefficients, min_plain_film
from texstab.film.reynolds_lcp import ChainStarts, FilmStates, forces, jacobians, solve_states
from texstab.film.sparse_cholesky import SparseCholesky, film_factor


@dataclass(frozen=True, eq=False)
class FilmSolution:
    """Film state at one journal position and velocity.

    Attributes
    ----------
    pressure:
        ``pbar`` relative to the cavitation pressure in units of ``P``, shape
        ``(n_zeta + 1, n_theta)`` (rows: ``zeta`` from -1/2 to 1/2; the edge rows hold
        ``p_a``; columns: ``theta_j = 2 pi j / n_theta``).
    active:
        Pressurised interior nodes, bool ``(n_zeta - 1, n_theta)``.
    force:
        Generalised force ``(F_x, F_y, M_sx, M_sy)`` (N, N, N m, N m), shape (4,).
    iterations:
        Number of linear solves of the active-set LCP.
    converged:
        Whether the complementarity problem converged.
    message:
        Solver status.
    pressure_scale:
        ``P = 12 mu |Omega| (R/C)^2`` (Pa).
    h0_min:
        Minimum plain film over the bearing (units of C).
    """

    pressure: NDArray[np.float64]
    active: NDArray[np.bool_]
    force: NDArray[np.float64]
    iterations: int
    converged: bool
    message: str
    pressure_scale: float
    h0_min: float


class BatchResult(NamedTuple):
    """Forces and Jacobians at ``Nt`` time samples.

    ``force`` (Nt, 4), ``dF_dq`` (Nt, 4, 4), ``dF_dqdot`` (Nt, 4, 4) (``[t, i, j] =
    dF_i/dq_j``), ``active`` (Nt, n_zeta-1, n_theta) final active sets and ``pressure``
    (Nt, n_zeta-1, n_theta) interior pressures (units of P; both reusable as the warm
    start of the next call), ``iterations`` (Nt,) linear solves per sample.
    """

    force: NDArray[np.float64]
    dF_dq: NDArray[np.float64]
    dF_dqdot: NDArray[np.float64]
    active: NDArray[np.bool_]
    iterations: NDArray[np.intp]
    pressure: NDArray[np.float64]


class _Solved(NamedTuple):
    solution: FilmSolution
    states: FilmStates  # the same solve, one state, band order


def lcp_budget(n_theta: int, n_zeta: int) -> int:
    """Default active-set budget (linear solves) of a cold LCP start on a grid: 50 up to
    10 000 cells, more on finer grids (a cold start needs 54 at 48 x 512, a
    deterministic texture)."""
    return max(50, n_theta * n_zeta // 200)


@dataclass(frozen=True, eq=False)
class FilmBearing:
    """Plain or textured hydrodynamic journal bearing with precomputed operators.

    Parameters
    ----------
    radius, length, clearance:
        Journal radius R, bearing length L, radial clearance C (m).
    viscosity:
        Dynamic viscosity mu (Pa s).
    p_ambient, p_cavitation:
        Edge (ambient) and cavitation pressures (Pa; only the difference matters,
        ``p_ambient >= p_cavitation``).
    texture:
        Bearing surface texture: homogenized, or resolved on the grid
        (``kind='deterministic'``; the grid must then resolve it, see
        :meth:`texstab.film.deterministic.DeterministicTexture.check_mesh`).
    n_theta, n_zeta:
        Grid: nodes around the circumference, axial intervals.  The defaults (48 x 12)
        are a quick grid for direct use of this class; a bearing built from a
        configuration (every command and study) gets the configuration's default,
        48 x 24 (:class:`texstab.config.schema.FilmMeshConfig`), unless it sets its own.
    max_iter, tol:
        Active-set LCP budget (linear solves) and relative complementarity tolerance;
        ``max_iter`` None: :func:`lcp_budget` of the grid.
    """

    radius: float
    length: float
    clearance: float
    viscosity: float
    p_ambient: float = 0.0
    p_cavitation: float = 0.0
    texture: Texture = field(default_factory=Texture)
    n_theta: int = 48
    n_zeta: int = 12
    max_iter: int | None = None
    tol: float = 1e-10
    mesh: FilmMesh = field(init=False, repr=False)
    operator: FaceOperator = field(init=False, repr=False)
    factor: SparseCholesky | None = field(init=False, repr=False)  # None: band Cholesky
    _scale: NDArray[np.float64] = field(init=False, repr=False)
    # the band positions of the grid twice around in theta (flat), and the offset into it
    # of every band position: node j rotated by k columns is at _rot_pos[_rot_base[j] + k]
    _rot_pos: NDArray[np.intp] = field(init=False, repr=False)
    _rot_base: NDArray[np.intp] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("radius", "length", "clearance", "viscosity"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be a positive finite number, got {v!r}")
            object.__setattr__(self, name, v)
        pa, pc = float(self.p_ambient), float(self.p_cavitation)
        if not (np.isfinite(pa) and np.isfinite(pc) and pa >= pc):
            raise ValueError(
                f"need finite p_ambient >= p_cavitation, got {self.p_ambient!r}, "
                f"{self.p_cavitation!r}"
            )
        object.__setattr__(self, "p_ambient", pa)
        object.__setattr__(self, "p_cavitation", pc)
        if self.max_iter is None:
            object.__setattr__(self, "max_iter", lcp_budget(self.n_theta, self.n_zeta))
        if int(self.max_iter) < 1 or not (float(self.tol) > 0.0):
            raise ValueError(
                f"need max_iter >= 1 and tol > 0, got max_iter={self.max_iter!r}, tol={self.tol!r}"
            )
        if not isinstance(self.texture, Texture):
            raise TypeError("texture must be a texstab.film.Texture")
        resolved = self.texture.resolved
        if resolved is not None:  # a texture drawn on the grid: it must be resolved
            resolved.check_mesh(int(self.n_theta), int(self.n_zeta))
            resolved.check_cell(self.radius, self.length)
        object.__setattr__(self, "mesh", FilmMesh.build(self.n_theta, self.n_zeta))
        gap = None if resolved is None else resolved.gap
        object.__setattr__(self, "operator", FaceOperator.build(self.mesh, self.beta, gap))
        op = self.operator  # the linear solver by mesh size (band below the crossover)
        object.__setattr__(self, "factor", film_factor(self.mesh, op.inner_a, op.inner_b))
        object.__setattr__(self, "_scale", self._state_scale())
        mesh = self.mesh
        rows, cols = np.divmod(mesh.perm, mesh.n_theta)
        object.__setattr__(self, "_rot_pos", np.concatenate([mesh.pos, mesh.pos], 1).ravel())
        object.__setattr__(self, "_rot_base", rows * 2 * mesh.n_theta + cols)

    # ------------------------------------------------------------------ scales
    @property
    def beta(self) -> float:
        """``(R/L)^2``."""
        return (self.radius / self.length) ** 2

    def pressure_scale(self, omega: float) -> float:
        """``P = 12 mu |Omega| (R/C)^2`` (Pa)."""
        return 12.0 * self.viscosity * abs(float(omega)) * (self.radius / self.clearance) ** 2

    def force_scale(self, omega: float) -> float:
        """``P R L`` (N): the force unit of :meth:`dimensionless_force`."""
        return self.pressure_scale(omega) * self.radius * self.length

    def edge_pressure(self, omega: float) -> float:
        """Dimensionless edge pressure ``p_a = (p_ambient - p_cavitation) / P``."""
        return (self.p_ambient - self.p_cavitation) / self.pressure_scale(omega)

    def dimensionless_force(self, force: ArrayLike, omega: float) -> NDArray[np.float64]:
        """``(F_x, F_y) / (P R L)`` and ``(M_sx, M_sy) / (P R L^2)``; shape of ``force``
        (..., 4)."""
        f = np.array(force, dtype=float)
        f /= self.force_scale(omega)
        f[..., 2:] /= self.length
        return f

    def _state_scale(self) -> NDArray[np.float64]:
        c = self.clearance
        return np.array([1.0 / c, 1.0 / c, self.length / c, self.length / c])

    @property
    def state_scale(self) -> NDArray[np.float64]:
        """``de/dq`` (4,): ``(1/C, 1/C, L/C, L/C)``; ``e = q * state_scale``."""
        return self._scale.copy()

    def force_unit(self, omega: float) -> NDArray[np.float64]:
        """Generalised force per unit pressure integral (4,): ``-P R L (1, 1, L, L)``
        (N, N, N m, N m); ``F = force_unit * int int p (cos, sin, zeta cos, zeta sin)``."""
        return -self.force_scale(omega) * np.array([1.0, 1.0, self.length, self.length])

    def eccentricity_state(self, q: ArrayLike) -> NDArray[np.float64]:
        """Dimensionless ``(ex0, ey0, ex1, ey1)``: ``e_x(zeta) = ex0 + zeta ex1``."""
        qa = np.asarray(q, dtype=float)
        if qa.shape != (4,) or not np.isfinite(qa).all():
            raise ValueError(f"q must be a finite array of shape (4,), got {qa!r}")
        return qa * self._scale

    # ------------------------------------------------------------------ solve
    def coefficients(
        self, e: NDArray[np.float64], edot: NDArray[np.float64], omega: float, derivatives: bool
    ) -> FaceCoefficients:
        """Operator data (:func:`texstab.film.reynolds.coefficients`) at dimensionless
        states ``e`` (S, 4) with rates ``edot = de/dtau`` (S, 4), speed ``omega`` (rad/s);
        contact is the caller's check (:meth:`check_contact`)."""
        return coefficients(
            self.operator,
            self.texture,
            e,
            edot,
            1.0 if omega > 0 else -1.0,
            self.edge_pressure(omega),
            derivatives,
        )

    def _states(
        self,
        e: NDArray[np.float64],
        qdot: NDArray[np.float64],
        omega: float,
        active: NDArray[np.bool_],
        derivatives: bool,
        chain: ChainStarts | None = None,
    ) -> FilmStates:
        """LCPs at dimensionless states ``e`` (S, 4) with journal velocities ``qdot``
        (S, 4) (m/s, rad/s) from the starting sets ``active`` (S, n_zeta-1, n_theta), or
        with ``chain`` from the sets predicted state by state (band order,
        :class:`~texstab.film.reynolds_lcp.ChainStarts`); contact and argument checks are
        the caller's."""
        coef = self.coefficients(e, qdot * (self._scale / abs(omega)), omega, derivatives)
        act = active.reshape(active.shape[0], -1)[:, self.mesh.perm]
        return solve_states(self.operator, coef, act, self.tol, self.max_iter,
                            factor=self.factor, chain=chain)  # fmt: skip

    def check_contact(self, e: NDArray[np.float64]) -> NDArray[np.float64]:
        """Minimum plain film (S,) of states ``e`` (S, 4); raises
        :class:`FilmContactError` (noting the sample when S > 1) where it touches."""
        hmin = min_plain_film(e)
        bad = ~(hmin > self.texture.contact_gap)
        if bad.any():
            t = int(np.flatnonzero(bad)[0])
            exc = FilmContactError(float(hmin[t]), self.texture.contact_gap)
            if e.shape[0] > 1:
                exc.add_note(f"at time sample {t} of {e.shape[0]}")
            raise exc
        return hmin

    def _generalised(self, f: NDArray[np.float64], omega: float) -> NDArray[np.float64]:
        """Dimensionless pressure integrals (S, 4) -> generalised forces (N, N, N m, N m),
        in place."""
        f *= -self.force_scale(omega)
        f[:, 2:] *= self.length
        return f

    def force_from_pressure(self, pressure: NDArray[np.float64], omega: float) -> NDArray:
        """Generalised force (4,) of a grid pressure (n_zeta+1, n_theta) (units of P)."""
        return self._generalised((self.mesh.force_matrix @ pressure.ravel())[None], omega)[0]

    def _solve(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        omega: float,
        active: NDArray[np.bool_] | None,
        derivatives: bool = False,
    ) -> _Solved:
        om = float(omega)
        if not (np.isfinite(om) and om != 0.0):
            raise ValueError(f"omega must be finite and non-zero, got {omega!r}")
        e = self.eccentricity_state(q)
        qd = np.asarray(qdot, dtype=float)
        if qd.shape != (4,) or not np.isfinite(qd).all():
            raise ValueError(f"qdot must be a finite array of shape (4,), got {qd!r}")
        hmin = float(self.check_contact(e[None])[0])
        mesh = self.mesh
        shape = (mesh.n_zeta - 1, mesh.n_theta)
        if active is None:
            act0 = np.ones((1, *shape), dtype=bool)
        else:
            act0 = np.asarray(active, dtype=bool)
            if act0.shape != shape:
                raise ValueError(f"active must have shape {shape}, got {act0.shape}")
            act0 = act0[None]
        st = self._states(e[None], qd[None], om, act0, derivatives)
        pressure = np.empty((mesh.n_zeta + 1, mesh.n_theta))
        pressure[0] = pressure[-1] = st.coef.p_a
        pressure[1:-1] = st.p[0][mesh.pos]
        force = self._generalised(forces(self.operator, st), om)[0]
        converged = bool(st.converged[0])
        its = int(st.iterations[0])
        if converged:
            message = f"converged in {its} solve(s)"
        else:
            message = (
                f"active-set LCP not converged after {its} solves (complementarity "
                f"violation {st.violation[0]:.3g} relative to max p)"
            )
        if not np.isfinite(force).all():  # any non-finite pressure reaches the force
            converged = False
            message = f"non-finite film pressure (h0_min = {hmin:.3g}); {message}"
            pressure = np.where(np.isfinite(pressure), pressure, 0.0)
            force = np.where(np.isfinite(force), force, 0.0)
        sol = FilmSolution(
            pressure=pressure,
            active=st.active[0][mesh.pos],
            force=force,
            iterations=its,
            converged=converged,
            message=message,
            pressure_scale=self.pressure_scale(om),
            h0_min=hmin,
        )
        return _Solved(sol, st)

    def solve(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        omega: float,
        active: NDArray[np.bool_] | None = None,
    ) -> FilmSolution:
        """Solve the cavitating film at journal state ``q`` (4,), rate ``qdot`` (4,), speed
        ``omega`` (rad/s, non-zero); ``active`` (n_zeta-1, n_theta) warm-starts the LCP
        (default: all pressurised). Never raises on non-convergence: check
        ``converged``. Raises :class:`FilmContactError` on contact."""
        return self._solve(q, qdot, omega, active).solution

    @staticmethod
    def _require(sol: FilmSolution) -> None:
        if not sol.converged:
            raise FilmConvergenceError(sol.message)

    def force(self, q: ArrayLike, qdot: ArrayLike, omega: float) -> NDArray[np.float64]:
        """Generalised film force (4,) (N, N, N m, N m); raises
        :class:`FilmConvergenceError` if the LCP does not converge."""
        sol = self.solve(q, qdot, omega)
        self._require(sol)
        return sol.force

    def force_and_jacobian(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        omega: float,
        active: NDArray[np.bool_] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray]:
        """Force (4,), ``dF/dq`` (4, 4), ``dF/dqdot`` (4, 4) and the final active set.

        The Jacobians are exact for the discrete problem with the converged active set
        held fixed (adjoint solves with the four force functionals on the same banded
        Cholesky factor). ``[i, j] = dF_i / dq_j``.
        """
        sol, dq, dqd = self.linearised(q, qdot, omega, active)
        return sol.force, dq, dqd, sol.active

    def linearised(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        omega: float,
        active: NDArray[np.bool_] | None = None,
    ) -> tuple[FilmSolution, NDArray[np.float64], NDArray[np.float64]]:
        """Film solution and its exact ``dF/dq`` (4, 4), ``dF/dqdot`` (4, 4) at one state
        (as :meth:`force_and_jacobian`, with the whole solution); raises
        :class:`FilmConvergenceError` if the LCP does not converge."""
        solved = self._solve(q, qdot, omega, active, derivatives=True)
        self._require(solved.solution)
        dq, dqd = self._jacobians(solved.states, float(omega))
        return solved.solution, dq[0], dqd[0]

    def dimensional_jacobians(
        self, d_de: NDArray[np.float64], d_dedot: NDArray[np.float64], omega: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Derivatives of the dimensionless pressure integrals w.r.t. ``e`` and
        ``edot = de/dtau`` (..., 4, 4) -> ``dF/dq``, ``dF/dqdot`` (..., 4, 4) (SI), in place."""
        unit = self.force_unit(omega)
        sq = self._scale
        d_de *= unit[:, None] * sq[None, :]
        d_dedot *= unit[:, None] * (sq / abs(omega))[None, :]
        return d_de, d_dedot

    def _jacobians(self, states: FilmStates, omega: float) -> tuple[NDArray, NDArray]:
        """Dimensional ``dF/dq``, ``dF/dqdot`` (S, 4, 4) of solved states."""
        ds, dr = jacobians(self.operator, states)
        return self.dimensional_jacobians(ds, dr, omega)

    def batch_full(
        self,
        Q: ArrayLike,
        Qdot: ArrayLike,
        omega: float,
        active: NDArray[np.bool_] | None = None,
        pressure: NDArray[np.float64] | None = None,
    ) -> BatchResult:
        """Forces and exact Jacobians at ``Nt`` samples ``Q``, ``Qdot`` (Nt, 4).

        The samples are solved one after the other, each from the set predicted from the
        solved sample before it, rotated with the journal (the film is axisymmetric: a
        rotated journal state has the rotated solution), by one step on that sample's
        factor (:class:`~texstab.film.reynolds_lcp.ChainStarts`). With ``active``
        (Nt, n_zeta-1, n_theta), e.g. ``BatchResult.active`` of a previous call at
        nearby states (the next Newton iterate), and its ``pressure`` (same shape), a
        sample starts from its cached set instead where the residual of that pressure is
        small (``ChainStarts.keep``; without ``pressure``: every sample from its cached
        set; ``pressure`` without ``active`` is an error). Without ``active`` (a first
        call), or when it holds one state's sets for samples that differ (the call after a
        harmonic balance's start from rest), the first sample starts from a full film (or
        that state's set); samples that are all one state are solved once. Only the
        starting sets depend on this: the solutions do not.
        Raises :class:`FilmConvergenceError` / :class:`FilmContactError` on failure.
        """
        Qa = np.asarray(Q, dtype=float)
        Qd = np.asarray(Qdot, dtype=float)
        if Qa.ndim != 2 or Qa.shape[1] != 4 or Qd.shape != Qa.shape:
            raise ValueError(f"Q and Qdot must both have shape (Nt, 4), got {Qa.shape}, {Qd.shape}")
        nt = Qa.shape[0]
        shape = (self.mesh.n_zeta - 1, self.mesh.n_theta)
        om = float(omega)
        if not (np.isfinite(om) and om != 0.0):
            raise ValueError(f"omega must be finite and non-zero, got {omega!r}")
        if not (np.isfinite(Qa).all() and np.isfinite(Qd).all()):
            raise ValueError("Q and Qdot must be finite")
        e = Qa * self._scale
        self.check_contact(e)
        one_state = not (np.ptp(Qa, axis=0).any() or np.ptp(Qd, axis=0).any())
        if active is None and one_state:
            # one state at every sample (a harmonic balance started from rest): solve once
            full = np.ones((1, *shape), dtype=bool)
            out = BatchResult(
                *(np.repeat(a, nt, axis=0) for a in self.batch_full(Qa[:1], Qd[:1], om, full))
            )
            out.iterations[1:] = 0  # the copies took no solve
            return out
        warm = np.ones(nt, dtype=bool)
        prev = None
        if active is None and pressure is not None:
            raise ValueError("pressure is the cache of active: pass both or neither")
        if active is not None:
            cache = np.asarray(active, dtype=bool)
            if cache.shape != (nt, *shape):
                raise ValueError(f"active must have shape {(nt, *shape)}, got {cache.shape}")
            if pressure is not None:
                prev = np.asarray(pressure, dtype=float)
                if prev.shape != cache.shape:
                    raise ValueError(f"pressure must have shape {cache.shape}, got {prev.shape}")
                prev = prev.reshape(nt, -1)[:, self.mesh.perm]
        if active is None or (not one_state and not (cache != cache[:1]).any()):
            # no cache, or one state's sets for samples that now differ: chained starts
            # from the first sample, started from a full film or that state's set
            cache = np.ones((nt, *shape), dtype=bool) if active is None else cache.copy()
            warm[1:] = False
            prev = None
        st = self._states(e, Qd, om, cache, True, self._chain_starts(Qa, warm, prev))
        if not st.converged.all():
            bad_t = np.flatnonzero(~st.converged)
            raise FilmConvergenceError(
                f"active-set LCP not converged after {self.max_iter} solves at samples "
                f"{bad_t.tolist()[:10]} (violation {st.violation[bad_t].max():.3g} of max p)"
            )
        F = self._generalised(forces(self.operator, st), om)
        if not np.isfinite(F).all():
            raise FilmConvergenceError(
                f"non-finite film force at samples "
                f"{np.flatnonzero(~np.isfinite(F).all(axis=1)).tolist()[:10]}"
            )
        Jq, Jd = self._jacobians(st, om)
        pos = self.mesh.pos
        return BatchResult(F, Jq, Jd, st.active[:, pos], st.iterations, st.p[:, pos])

    def _chain_starts(
        self, Q: NDArray[np.float64], warm: NDArray[np.bool_], pressure: NDArray | None
    ) -> ChainStarts:
        """:class:`~texstab.film.reynolds_lcp.ChainStarts` of samples ``Q`` (Nt, 4): the
        change of the journal's angular position from each sample to the next in whole
        grid columns (the shifts from sample 0 rounded, then differenced)."""
        mesh = self.mesh
        phi = np.arctan2(Q[:, 1], Q[:, 0])
        shift = np.rint((phi - phi[0]) / mesh.d_theta).astype(np.intp)
        step = np.diff(shift, prepend=shift[:1]) % mesh.n_theta
        return ChainStarts(step, self._rot_pos, self._rot_base, warm, pressure)

    def batch(
        self,
        Q: ArrayLike,
        Qdot: ArrayLike,
        omega: float,
        active: NDArray[np.bool_] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(F (Nt, 4), dF_dq (Nt, 4, 4), dF_dqdot (Nt, 4, 4))``; see :meth:`batch_full`."""
        r = self.batch_full(Q, Qdot, omega, active)
        return r.force, r.dF_dq, r.dF_dqdot
