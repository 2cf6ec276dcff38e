"""Bearing films with mass-conserving (JFO) cavitation as one force with memory.

The JFO film carries its void content from time sample to time sample, so the film
forces of a periodic orbit are those of the *periodic* film along the orbit
(:func:`texstab.film.periodic_film`), and they depend on the motion at earlier
samples.  :class:`MemoryBearingForces` implements
:class:`texstab.hbm.memory.MemoryForce` for the bearing DOFs ``(u_x, u_y, s_x, s_y)``
of every bearing: the periodic forces, their exact derivatives along the motion
directions asked for (the harmonic balance's harmonics; each bearing's film is
differentiated only along the directions that move its journal: bearings do not
share a film), and for the Floquet analysis the per-step linearisation of the films
(:class:`FilmSteps`), matrix-free: the film state of a JFO bearing is its BDF2 pair
of void contents ``(v^j, v^{j-1})`` (``2 n`` per bearing) and its tangents are small
dense products with the compressed step maps of the periodic film
(:mod:`texstab.film.step_map`: the steps' outputs on their ruptured nodes, formed once
by the harmonic balance's last evaluation; no further solves).

Bearings with Reynolds cavitation in the same rotor keep their memoryless film
(block-diagonal in time, no state).

The explicit dependence of the periodic film on the period at fixed samples (its
step length) is exact too (``PeriodicFilm.dF_dperiod``), so ``dR/dw`` is exact.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from texstab.film.bearing import FilmBearing
from texstab.film.characteristics import striated_fill_fraction
from texstab.film.errors import FilmConvergenceError
from texstab.film.periodic import CAVITATION_MODELS, PeriodicFilm, periodic_film
from texstab.film.reynolds import node_film
from texstab.film.transient import SCHEMES, journal_state, step, tangent
from texstab.hbm.memory import PeriodicEvaluation
from texstab.system.forces import _same, film_errors


class FilmSteps:
    """Step linearisation of the periodic films of a rotor's bearings (matrix-free).

    State layout: for each JFO bearing in order, ``(dv^j, dv^{j-1})`` on the nodes
    that rupture at some step of its periodic film (``nodes[i]``, sorted band
    positions of its film: a void content vanishes elsewhere; ``2 len(nodes[i])``
    entries); Reynolds bearings have none (``nodes[i]`` is ``None``).  Implements
    the interface of :class:`texstab.hbm.memory.StepLinearization` used by
    :class:`texstab.hbm.memory.HybridMonodromy`: ``instantaneous(j)``,
    ``memory_force(j, dy)``, ``advance(j, dx, dv, dy)``.
    """

    def __init__(
        self, bearings: Sequence[FilmBearing], films: Sequence[PeriodicFilm], speed: float
    ) -> None:
        self.bearings = tuple(bearings)
        self.films = tuple(films)
        self.speed = float(speed)
        self.n_samples = int(self.films[0].force.shape[0])
        self.n_dofs = 4 * len(self.bearings)
        # the compressed step maps of the JFO films (their tangents without solves)
        self._maps = [f.step_maps if f.cavitation == "jfo" else None for f in self.films]
        if any(f.cavitation == "jfo" and f.step_maps is None for f in self.films):
            raise ValueError("FilmSteps needs JFO films solved with derivatives (step_maps)")
        self._offsets: list[int | None] = []
        self.nodes: list[np.ndarray | None] = []
        # per JFO bearing and step: the step's ruptured nodes as positions in nodes[i]
        self._local: list[list[np.ndarray] | None] = []
        offset = 0
        for bearing, maps in zip(self.bearings, self._maps, strict=True):
            if maps is None:
                self._offsets.append(None)
                self.nodes.append(None)
                self._local.append(None)
                continue
            nodes = np.unique(np.concatenate([mp.rows for mp in maps]))
            position = np.full(bearing.operator.n, -1, dtype=np.intp)
            position[nodes] = np.arange(nodes.size)
            self._offsets.append(offset)
            self.nodes.append(nodes)
            self._local.append([position[mp.rows] for mp in maps])
            offset += 2 * nodes.size
        self.n_states = offset
        nt, nd = self.n_samples, self.n_dofs
        self._fx = np.zeros((nt, nd, nd))
        self._fv = np.zeros((nt, nd, nd))
        self._dv_motion: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        # per JFO bearing and step: the step map's columns on the nodes ruptured at the
        # two previous steps and their rows in the state (:meth:`_memory_block`)
        self._memory: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        # the new contents' response to the previous ones, from the last memory_force
        # call (advance at the same step and block reuses it: the step is linear)
        self._dv_memory: tuple[int, np.ndarray, dict[int, np.ndarray]] | None = None
        # the JFO films' step derivatives are computed when first asked for (only the
        # Floquet analysis needs them, not the harmonic balance's evaluations)
        self._done = np.zeros(nt, dtype=bool)
        for i, film in enumerate(self.films):
            if film.cavitation != "jfo":  # memoryless: the diagonal blocks of its Jacobian
                sl = slice(4 * i, 4 * i + 4)
                idx = np.arange(nt)
                self._fx[:, sl, sl] = film.dF_dq[idx, :, idx, :]
                self._fv[:, sl, sl] = film.dF_dqdot[idx, :, idx, :]

    def _step_derivatives(self, j: int) -> None:
        """Fill ``_fx[j]``, ``_fv[j]`` and ``_dv_motion[(i, j)]`` of the JFO films."""
        if self._done[j]:
            return
        for i, (bearing, film) in enumerate(zip(self.bearings, self.films, strict=True)):
            if film.cavitation != "jfo":
                continue
            sl = slice(4 * i, 4 * i + 4)
            unit, sq = self._units(bearing)
            mp = self._maps[i][j]
            mk = mp.rows.size
            df, dv = mp.motion[mk:, :8], mp.motion[:mk, :8]
            rate = sq / abs(self.speed)
            self._fx[j, sl, sl] = unit[:, None] * df[:, :4] * sq[None, :]
            self._fv[j, sl, sl] = unit[:, None] * df[:, 4:] * rate[None, :]
            # the new content's response to the motion (on the step's ruptured nodes),
            # per SI unit of q and qdot
            self._dv_motion[(i, j)] = (dv[:, :4] * sq[None, :], dv[:, 4:] * rate[None, :])
        self._done[j] = True

    def _memory_block(self, i: int, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(G, rows1, rows2)`` of bearing ``i`` at step ``j``: the columns ``G`` ((m_j +
        4), u) of its step map on the ``u`` nodes ruptured at step ``j - 1`` or ``j - 2``
        (:meth:`~texstab.film.step_map.StepMap.on_previous`) and those nodes' rows in
        the state's ``v^{j-1}`` and ``v^{j-2}`` parts."""
        key = (i, j)
        if key not in self._memory:
            maps, nodes, offset = self._maps[i], self.nodes[i], self._offsets[i]
            assert maps is not None and nodes is not None and offset is not None
            union, g = maps[j].on_previous(maps[j - 1].rows, maps[(j - 2) % self.n_samples].rows)
            pos = offset + np.searchsorted(nodes, union)
            self._memory[key] = (g, pos, pos + nodes.size)
        return self._memory[key]

    def support(self) -> np.ndarray:
        """State entries that can be nonzero entering the period: the void contents
        ``v^{-1}``, ``v^{-2}`` live on the nodes ruptured at the last two steps."""
        out = []
        for nodes, local, offset in zip(self.nodes, self._local, self._offsets, strict=True):
            if offset is None:
                continue
            out.append(offset + local[-1])
            out.append(offset + nodes.size + local[-2])
        return np.concatenate(out) if out else np.zeros(0, dtype=int)

    def _units(self, bearing: FilmBearing) -> tuple[np.ndarray, np.ndarray]:
        return bearing.force_unit(self.speed), bearing.state_scale

    def instantaneous(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """``dF_j/dq_j`` and ``dF_j/dqdot_j`` (4 nb, 4 nb) at fixed previous contents."""
        self._step_derivatives(j)
        return self._fx[j], self._fv[j]

    def memory_force(self, j: int, dy: np.ndarray) -> np.ndarray:
        """Force (4 nb, k) of the previous-content perturbations ``dy`` (m, k) at step ``j``.

        ``dy`` must vanish off the nodes ruptured at step ``j - 1`` in its ``v^{j-1}``
        part and off those ruptured at step ``j - 2`` in its ``v^{j-2}`` part
        (cyclically), as every state of the hybrid monodromy does (:meth:`support`,
        :meth:`advance`): the step maps read both parts on the union of those nodes,
        as one product with the combined right-hand side ``vol (a1 dv^{j-1} + a2
        dv^{j-2})``."""
        out = np.zeros((self.n_dofs, dy.shape[1]))
        responses: dict[int, np.ndarray] = {}
        for i, (bearing, maps, offset) in enumerate(
            zip(self.bearings, self._maps, self._offsets, strict=True)
        ):
            if offset is None:
                continue
            mp = maps[j]
            g, rows1, rows2 = self._memory_block(i, j)
            rhs = dy[rows1] * mp.scale[0]
            if mp.scale[1] != 0.0:
                rhs += dy[rows2] * mp.scale[1]
            y = g @ rhs
            mk = mp.rows.size
            out[4 * i : 4 * i + 4] = bearing.force_unit(self.speed)[:, None] * y[mk:]
            responses[i] = y[:mk]
        self._dv_memory = (j, dy, responses)
        return out

    def advance(self, j: int, dx: np.ndarray, dv: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """New state (m, k) after step ``j`` from ``dq_j, dqdot_j`` (4 nb, k) and ``dy``."""
        out = np.empty_like(dy)  # every row is set below (the state is the JFO films')
        cached = self._dv_memory
        if cached is None or cached[0] != j or cached[1] is not dy:
            self.memory_force(j, dy)
            cached = self._dv_memory
        assert cached is not None
        self._step_derivatives(j)
        for i, offset in enumerate(self._offsets):
            if offset is None:
                continue
            sl = slice(4 * i, 4 * i + 4)
            dv_q, dv_qdot = self._dv_motion[(i, j)]
            m = self.nodes[i].size
            out[offset : offset + m] = 0.0
            out[offset + self._local[i][j]] = cached[2][i] + dv_q @ dx[sl] + dv_qdot @ dv[sl]
            out[offset + m : offset + 2 * m] = dy[offset : offset + m]
        return out


class MemoryBearingForces:
    """Film forces of several bearings, some with JFO cavitation (a force with memory).

    ``evaluate_periodic(x, v, w)`` with ``x, v`` of shape (Nt, 4 nb) (m, rad; m/s,
    rad/s), samples ``t_j = j T / Nt`` of a motion of period ``T = 2 pi / w``, returns
    a :class:`texstab.hbm.memory.PeriodicEvaluation`.  ``speed`` is the shaft speed
    (rad/s), which may change between calls.  The periodic void content of each JFO
    bearing starts the next evaluation with the same number of samples (Newton
    iterations move the orbit little).
    """

    def __init__(
        self,
        bearings: Sequence[FilmBearing],
        speed: float,
        names: Sequence[str],
        cavitation: Sequence[str],
    ) -> None:
        self.bearings = tuple(bearings)
        self.speed = float(speed)
        self.names = tuple(names)
        self.cavitation = tuple(cavitation)
        if len(self.cavitation) != len(self.bearings) or len(self.names) != len(self.bearings):
            raise ValueError(
                f"{len(self.bearings)} bearings need as many names and cavitation models, "
                f"got {len(self.names)} and {len(self.cavitation)}"
            )
        for name, model in zip(self.names, self.cavitation, strict=True):
            if model not in CAVITATION_MODELS:
                raise ValueError(
                    f"bearing {name}: cavitation must be one of {CAVITATION_MODELS}, "
                    f"got {model!r}"
                )
        self.n_dofs = 4 * len(self.bearings)
        self.n_states = sum(
            2 * b.operator.n for b, c in zip(self.bearings, self.cavitation, strict=True)
            if c == "jfo"
        )
        self._start: dict[tuple[int, int], PeriodicFilm] = {}
        self.n_film_solves = 0
        self.last: tuple[PeriodicFilm, ...] | None = None
        self._last: tuple[np.ndarray, np.ndarray, tuple[float, float], PeriodicEvaluation] | None
        self._last = None

    def evaluate_periodic(
        self,
        x: np.ndarray,
        v: np.ndarray,
        w: float,
        directions: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> PeriodicEvaluation:
        """See :class:`texstab.hbm.memory.MemoryForce`; ``directions`` (Nt, 4 nb, K)."""
        # The Floquet analysis of a converged orbit asks again for the samples of the
        # last Newton residual (resynthesised, so equal to round-off), without
        # directions: answer from memory instead of solving the periodic films again.
        last = self._last
        if (
            last is not None
            and last[2] == (w, self.speed)
            and _same(last[0], x)
            and _same(last[1], v)
            and directions is None
        ):
            return last[3]
        out = self._evaluate_periodic(x, v, w, directions)
        self._last = (x.copy(), v.copy(), (w, self.speed), out)
        return out

    def _evaluate_periodic(
        self, x: np.ndarray, v: np.ndarray, w: float, directions
    ) -> PeriodicEvaluation:
        nt = x.shape[0]
        period = 2.0 * np.pi / w
        nd = self.n_dofs
        k = 0 if directions is None else directions[0].shape[2]
        f = np.zeros((nt, nd))
        jd = np.zeros((nt, nd, k))
        jp = np.zeros((nt, nd))
        films = []
        for i, (bearing, model) in enumerate(zip(self.bearings, self.cavitation, strict=True)):
            sl = slice(4 * i, 4 * i + 4)
            # a bearing's film sees only the directions that move its journal
            if directions is None:
                cols = np.zeros(0, dtype=int)
                dirs = (np.zeros((nt, 4, 0)), np.zeros((nt, 4, 0)))
            else:
                dq, dqd = directions[0][:, sl], directions[1][:, sl]
                cols = np.flatnonzero(np.any(dq != 0, axis=(0, 1)) | np.any(dqd != 0, axis=(0, 1)))
                dirs = (dq[:, :, cols], dqd[:, :, cols])
            with film_errors(self.names[i], f"{model} film"):
                film = periodic_film(
                    bearing,
                    self.speed,
                    period,
                    x[:, sl],
                    v[:, sl],
                    cavitation=model,
                    derivatives=True,
                    start=self._start.get((i, nt)),
                    directions=dirs,
                )
            if model == "jfo":
                self._start[(i, nt)] = film  # state and partitions start the next call
            self.n_film_solves += nt * max(film.periods, 1)
            f[:, sl] = film.force
            jd[:, sl, cols] = film.dF_ddirections
            jp[:, sl] = film.dF_dperiod
            films.append(film)
        self.last = tuple(films)
        return PeriodicEvaluation(
            force=f,
            dfdd=None if directions is None else jd,
            dfdw=jp * (-period / w),  # T = 2 pi / w
            steps=FilmSteps(self.bearings, films, self.speed),  # type: ignore[arg-type]
        )


class FilmHistory:
    """The films of a rotor's bearings in time integration, JFO ones with their state.

    Each step the integrator asks for the films at the *end* of the step,
    :meth:`trial` ``(q, qdot)`` at ``t_{n+1}`` from the committed state, as many
    times as its Newton iteration needs, then :meth:`commit` accepts the last trial.
    A JFO bearing advances its void content by one step (backward Euler for the first
    step, BDF2 after: second order, like the generalized-alpha rotor scheme) and
    returns the exact ``dF/dq``, ``dF/dqdot`` at fixed previous contents; a Reynolds
    bearing is the memoryless film at that state.  The JFO films start full (no
    void): the film forgets its start within about a revolution (its one-period
    memory is about 0.01 on the reference rotor); :meth:`start` sets the initial
    state.
    """

    def __init__(self, bearings: Sequence[FilmBearing], cavitation: Sequence[str]) -> None:
        self.bearings = tuple(bearings)
        self.cavitation = tuple(cavitation)
        nb = len(self.bearings)
        self._content: list[np.ndarray | None] = [
            np.zeros(b.operator.n) if c == "jfo" else None
            for b, c in zip(self.bearings, self.cavitation, strict=True)
        ]
        self._content_prev: list[np.ndarray | None] = [None] * nb
        self._active: list[np.ndarray | None] = [None] * nb
        self._pending: list[tuple[np.ndarray | None, np.ndarray]] | None = None
        self.n_film_solves = 0
        self.cavitated_fraction = np.zeros(nb)

    def start(
        self, q: np.ndarray, qdot: np.ndarray, speed: float, period: float
    ) -> np.ndarray:
        """Set the films' state at the initial journal state and return their force (4 nb,).

        A JFO film starts from the Reynolds (Swift-Stieber) film of that state with its
        ruptured zone holding the striated content of a Couette flux conserved from the
        rupture line: a state that does not depend on the time step, so that the
        scheme keeps its order.  The force is the film's at that instant (a step of
        ``1e-9 period`` from it, not committed).
        """
        for i, (b, model) in enumerate(zip(self.bearings, self.cavitation, strict=True)):
            if model != "jfo":
                continue
            sl = slice(4 * i, 4 * i + 4)
            sol = b.solve(q[sl], qdot[sl], speed)
            if not sol.converged:
                raise RuntimeError(f"initial Reynolds film did not converge: {sol.message}")
            h = node_film(b.operator, b.eccentricity_state(q[sl])[None])[0]
            grid_h = b.mesh.to_grid(h)
            fill = striated_fill_fraction(grid_h, sol.active, np.sign(speed))
            self._content[i] = b.mesh.to_vector((1.0 - fill) * grid_h)
            self._content_prev[i] = None
            self._active[i] = b.mesh.to_vector(sol.active)
        f, _, _ = self.trial(q, qdot, speed, 1e-9 * period)
        self._pending = None  # an instantaneous force: the state stays as set
        return f

    def trial(
        self, q: np.ndarray, qdot: np.ndarray, speed: float, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Films at the step's end state ``q, qdot`` (4 nb,) (m, rad; m/s, rad/s), after
        ``dt`` (s) at shaft speed ``speed`` (rad/s): ``F`` (4 nb,), ``dF/dq``, ``dF/dqdot``
        (4 nb, 4 nb).  Raises ``FilmContactError`` at the bearing wall."""
        n4 = 4 * len(self.bearings)
        f = np.zeros(n4)
        jx = np.zeros((n4, n4))
        jv = np.zeros((n4, n4))
        pending = []
        eye = np.eye(4)
        for i, (b, model) in enumerate(zip(self.bearings, self.cavitation, strict=True)):
            sl = slice(4 * i, 4 * i + 4)
            self.n_film_solves += 1
            if model != "jfo":
                f[sl], jx[sl, sl], jv[sl, sl], act = b.force_and_jacobian(
                    q[sl], qdot[sl], speed, self._active[i]
                )
                pending.append((None, act))
                continue
            e, edot = journal_state(b, q[sl], qdot[sl], speed)
            v1, v2 = self._content[i], self._content_prev[i]
            scheme = SCHEMES["euler" if v2 is None else "bdf2"]
            start = self._active[i] if self._active[i] is not None else v1 <= 0.0
            try:
                st = step(b, speed, abs(speed) * dt, scheme, e, edot, v1, v2, start)
            except FilmConvergenceError as err:
                raise RuntimeError(f"JFO film step did not converge: {err}") from err
            unit, sq = b.force_unit(speed), b.state_scale
            df_e, _ = tangent(b, st, None, None, 4, de=eye)
            df_ed, _ = tangent(b, st, None, None, 4, dedot=eye)
            f[sl] = unit * st.fint
            jx[sl, sl] = unit[:, None] * df_e * sq[None, :]
            jv[sl, sl] = unit[:, None] * df_ed * (sq / abs(speed))[None, :]
            pending.append((st.void, st.solved.active))
        self._pending = pending
        return f, jx, jv

    def commit(self) -> None:
        """Accept the last :meth:`trial` as the state at the end of the step."""
        if self._pending is None:
            raise RuntimeError("commit without a trial step")
        for i, (void, act) in enumerate(self._pending):
            self._active[i] = act
            if void is not None:
                self._content_prev[i], self._content[i] = self._content[i], void
                self.cavitated_fraction[i] = float(np.mean(~act))
        self._pending = None
