"""Criticality of the rotor's Neimark-Sacker (or flip) boundaries by time integration.

A single-frequency harmonic balance cannot follow the torus born at a
Neimark-Sacker point, so the rotor is integrated just on the unstable side of
the boundary and its Poincare section (once per revolution) is judged by
:func:`texstab.hbm.criticality.ns_criticality`: at two offsets ``delta`` and
``4 delta`` the motion starts on the (unstable) harmonic-balance orbit plus a
small kick along the critical Floquet eigenvector; settling on a small torus
whose radius grows like ``sqrt(delta)`` (ratio ~2) is *supercritical*, leaving
for a distant attractor of the same size at both offsets (ratio ~1) is
*subcritical*, and there the parameter is stepped back into the stable side,
each step restarting from the previous end state, until the motion collapses
onto the stable orbit: the hysteresis width.

The section is the full state ``z = (x, v)`` (``2 N``) at ``t = k T``; its
distance from the orbit's point ``z*`` is measured on the journal
displacements ``(u_x, u_y)`` of every bearing in units of its clearance (the
other components get an infinite scale).  A run of ``n`` revolutions is one
continuous :func:`~texstab.system.simulate.simulate` call whose full state is
kept once per revolution (``Simulation.section_states``).  The offset ``delta``
is guessed from the spectral radius either side of the boundary
(:func:`offset_for_growth`) and refined on the orbit's own spectral radius
(:func:`refine_offset`) so that the critical multiplier at ``delta`` has modulus
``1 + growth`` (default 1.03): the departure is measurable in tens of revolutions.

Before the settled runs, the normal form of the section map fitted to one transient
and one check run (:func:`rotor_transient_criticality`) decides a supercritical
boundary: in the modal coordinates of the critical and the slow Floquet modes
(:meth:`RotorSection.modal_coordinates`), with the Floquet linear part and the
integrator's own fixed point, the slow modes eliminated onto the centre manifold.

A run that touches the bearing wall has left for a distant motion: the verdict
is subcritical (no hysteresis width: the integration cannot go on past contact),
unless the orbit itself is within ``contact_margin`` of contact (undetermined).
Only memoryless (Reynolds) films: the film of a mass-conserving bearing has a
state of its own that a restart from ``(x, v)`` would not carry.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from texstab.hbm.criticality import (
    NSCriticality,
    TransientCriticality,
    ns_criticality,
    transient_criticality,
)
from texstab.hbm.floquet import floquet_hbm
from texstab.hbm.fourier import nabla_matrix, synthesis_matrix
from texstab.hbm.reduction import CraigBampton, craig_bampton
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import (
    OperatingPoint,
    orbit_amplitudes,
    solve_operating_point,
)
from texstab.system.simulate import simulate

PARAMETERS = ("speed", "unbalance")
#: Exponentials of the monodromy whose eigenvector gives the kick: it is the state at
#: ``-T / (2 n)`` (the midpoint rule's start), 1/256 of a period before the section.
KICK_SAMPLES = 128


@dataclass(frozen=True)
class IntegrationSettings:
    """How a boundary is probed (defaults chosen on the reference rotor, docs/theory/system.md).

    Attributes:
        steps_per_revolution: fixed time steps per revolution.
        newton_tol: Newton tolerance of each step (journal displacement increment,
            fraction of C): 1e-7 moves the section states by 1e-8 C against 1e-10 (20
            revolutions at a transverse boundary), four orders below the smallest tori,
            for 2.05 instead of 2.41 film solves a step.
        growth: ``|mu| - 1`` aimed at the first offset ``delta``.
        kick: initial offset along the critical eigenvector, fraction of the clearance
            (largest journal displacement).
        departure: a run has left the orbit when its settled distance exceeds this
            multiple of the kick (the kick is along the growing eigenvector, so a distance
            that settled above it grew and saturated: a small torus counts).
        n_transient, n_keep, settle_tol, max_periods: as in
            :func:`~texstab.hbm.criticality.ns_criticality` (revolutions).
        hysteresis_steps: steps of ``delta`` into the stable side (subcritical only).
        collapse: the distant motion has collapsed below this fraction of its size.
        fit: decide first from the normal form fitted to a transient
            (:func:`~texstab.hbm.criticality.transient_criticality`, one continuous run
            of ``n_fit`` revolutions kicked by ``fit_kick`` clearances and one check run
            of ``n_check`` at the predicted radius, its last ``check_keep`` within
            ``check_tol``); the settled runs above decide only where it does not
            confirm a supercritical boundary (and measure the hysteresis).  The fit is
            made in the critical and the slow modal coordinates: the modes whose
            multiplier ``rho`` has ``|rho| ** n_fit > slow_decay``, at most ``max_slow``
            coordinates; it is not tried where a mode left out would not have decayed
            within the run (``|rho| ** n_fit > manifold_decay``: no spectral gap).
        contact_margin: a run that touches the wall has left for a distant motion
            (subcritical) only if the orbit's own smallest film is at least this many
            clearances above the contact gap (else undetermined: the orbit is next to
            the wall, a small departure touches it).
    """

    steps_per_revolution: int = 32
    newton_tol: float = 1e-7
    growth: float = 0.03
    kick: float = 0.01
    departure: float = 1.5
    n_transient: int = 40
    n_keep: int = 15
    settle_tol: float = 0.15
    max_periods: int = 400
    hysteresis_steps: int = 6
    collapse: float = 0.1
    fit: bool = True
    fit_kick: float = 0.04
    n_fit: int = 30
    n_check: int = 20
    check_keep: int = 10
    check_tol: float = 0.2
    manifold_decay: float = 0.1
    slow_decay: float = 0.02
    max_slow: int = 3
    contact_margin: float = 0.25


class WallContact(RuntimeError):
    """A probing run touched the bearing wall at parameter ``p``."""

    def __init__(self, p: float, why: str) -> None:
        super().__init__(f"wall contact at parameter {p:.6g}: {why}")
        self.p = p


@dataclass(frozen=True, eq=False)
class RotorCriticality:
    """Verdict and evidence of one rotor boundary (SI units, distances in clearances).

    Attributes:
        criticality: ``'supercritical'``, ``'subcritical'`` or ``'undetermined'``.
        parameter: ``'speed'`` (rad/s) or ``'unbalance'`` (kg m).
        boundary: ``p*``; side: ``+1``/``-1``, the unstable side; delta: first offset.
        result: the settled runs' classifier's result (None after a wall contact or
            where the fitted normal form decided).
        moduli: ``|mu|`` of the critical multiplier at the probing parameters (two for
            the settled runs, one for the fit).
        sections: journal Poincare points ``(n, 2 nb)`` / C of the runs (fit and check
            run, or the two settled runs).
        fit: the transient's normal-form verdict (None if not tried).
        method: ``'normal form of the transient'`` or ``'settled runs'``.
        revolutions: revolutions integrated in all; wall_s: wall time (s).
        note: why the verdict is what it is when it is not the ratio (contact, ...).
    """

    criticality: str
    parameter: str
    boundary: float
    side: float
    delta: float
    result: NSCriticality | None
    moduli: np.ndarray
    sections: tuple[np.ndarray, ...] = field(default_factory=tuple)
    revolutions: int = 0
    wall_s: float = 0.0
    note: str = ""
    fit: TransientCriticality | None = None
    method: str = "settled runs"

    @property
    def hysteresis(self) -> float | None:
        """Width of the coexistence range (units of the parameter), subcritical only."""
        return None if self.result is None else self.result.hysteresis


def offset_for_growth(
    p_stable: float, rho_stable: float, p_unstable: float, rho_unstable: float, growth: float
) -> tuple[float, float, float]:
    """Boundary, unstable side and offset from a bracket of spectral radii.

    The spectral radius is taken linear in ``p`` through the two points; the boundary
    is where it is 1, the offset where it is ``1 + growth`` (capped to 5 times the
    bracket width and at least a tenth of it).

    Returns:
        ``(p*, side, delta)``.
    """
    if not (rho_stable <= 1.0 < rho_unstable) or p_stable == p_unstable:
        raise ValueError(
            f"no stability change in the bracket: rho({p_stable:.6g}) = {rho_stable:.6g}, "
            f"rho({p_unstable:.6g}) = {rho_unstable:.6g}"
        )
    slope = (rho_unstable - rho_stable) / (p_unstable - p_stable)
    p_star = p_stable + (1.0 - rho_stable) / slope
    width = abs(p_unstable - p_stable)
    delta = float(np.clip(growth / abs(slope), 0.1 * width, 5.0 * width))
    return float(p_star), float(np.sign(p_unstable - p_stable)), delta


def refine_offset(
    spectral_radius: Callable[[float], float], p_star: float, side: float, delta: float,
    growth: float, max_solves: int = 5, max_fraction: float = 0.05,
    same_kind: Callable[[float], bool] | None = None,
) -> float:
    """The offset ``delta`` at which the orbit's spectral radius is ``1 + growth``
    (within 30 %), refined from the bracket's guess by the secant rule on
    ``spectral_radius(p* + side delta)`` (one harmonic-balance orbit per step).

    The bracket's straight line is a poor guess when the search bracket is narrow: the
    spectral radius jumps across the boundary (a film node joining the cavitated set)
    and then grows at its own slope, so a guess capped by the bracket's width can land
    at ``|mu| - 1`` ten times smaller than aimed (slow, inconclusive runs).  Each step
    stays within a factor 4 of the previous offset, and no offset exceeds
    ``max_fraction |p*|`` (the verdict is local: where the spectral radius grows
    slowly, an offset far past the boundary probes another motion; 5 % is the
    largest offset the bracket rule gave at the 1 % searches the verdicts were
    developed on).  ``same_kind(p)`` false (the critical multiplier is no longer of
    the boundary's kind there: two real multipliers near -1 met and left as a complex
    pair, or a pair split on the real axis) caps the offset at half the offset tried:
    past such a collision the runs would probe another bifurcation.  Returns the last
    offset tried whose spectral radius exceeded 1 closest to the aim (or the last
    offset)."""
    aim = 1.0 + growth
    cap = max_fraction * abs(p_star)
    delta = min(delta, cap)
    tried: list[tuple[float, float]] = []
    for _ in range(max_solves):
        if same_kind is not None and not same_kind(p_star + side * delta):
            cap = delta = 0.5 * delta
            continue
        rho = spectral_radius(p_star + side * delta)
        tried.append((delta, rho))
        if abs(rho - aim) <= 0.3 * growth or (rho < aim and delta >= cap):
            break
        if len(tried) >= 2 and tried[-1][1] != tried[-2][1]:
            (d0, r0), (d1, r1) = tried[-2], tried[-1]
            guess = d1 + (aim - r1) * (d1 - d0) / (r1 - r0)
        else:
            guess = delta * (growth / (rho - 1.0) if rho > 1.0 else 4.0)
        delta = float(np.clip(guess, delta / 4.0, 4.0 * delta)) if guess > 0 else 4.0 * delta
        delta = min(delta, cap)
    else:
        above = [t for t in tried if t[1] > 1.0 and t[0] <= cap]
        if above:
            return min(above, key=lambda t: abs(t[1] - aim))[0]
    return tried[-1][0] if tried and tried[-1][0] <= cap else delta


def critical_kind(multipliers: np.ndarray) -> str:
    """``'flip'`` if the multiplier of largest modulus is real and negative, else
    ``'neimark-sacker'`` (complex) or ``'fold'`` (real, positive)."""
    mu = np.asarray(multipliers)
    m = mu[int(np.argmax(np.abs(mu)))]
    if abs(m.imag) > 1e-6 * abs(m):
        return "neimark-sacker"
    return "flip" if m.real < 0 else "fold"


def kick_along(mode: np.ndarray, journal: np.ndarray, scale: np.ndarray,
               amplitude: float) -> np.ndarray:
    """``Re mode`` (2N,) scaled so that its largest journal entry ``/ scale`` is
    ``amplitude``."""
    z = mode.real
    return amplitude * z / np.max(np.abs(z[journal] / scale[journal]))


class RotorSection:
    """The rotor's Poincare map and its harmonic-balance orbit in one parameter.

    Args:
        system: the rotor-bearing system (Reynolds films).
        parameter: ``'speed'`` or ``'unbalance'``; the other is held at ``speed`` /
            ``unbalance`` (None: the configured unbalance).
        warm: (2Nh+1, 4 nb) bearing-DOF harmonics near the boundary (Newton's start).
        newton_tol: the time integration's Newton tolerance (fraction of C).
    """

    def __init__(
        self,
        system: RotorBearingSystem,
        parameter: str,
        speed: float,
        unbalance: float | None,
        steps_per_revolution: int,
        warm: np.ndarray | None = None,
        newton_tol: float = 1e-10,
    ) -> None:
        if parameter not in PARAMETERS:
            raise ValueError(
                f"criticality by time integration varies {' or '.join(PARAMETERS)}, "
                f"not {parameter!r}"
            )
        jfo = [b.name for b in system.config.bearings if b.cavitation != "reynolds"]
        if jfo:
            raise ValueError(
                "criticality by time integration needs Reynolds films (the state of a "
                f"mass-conserving film is not restarted); bearing(s) {', '.join(jfo)} "
                "are jfo"
            )
        self.system = system
        self.parameter = parameter
        self.speed = speed
        self.unbalance = unbalance
        self.steps = steps_per_revolution
        self.warm = warm
        self.newton_tol = newton_tol
        self.revolutions = 0
        self._orbits: dict[float, OperatingPoint] = {}
        n = system.rotor.n_dof
        scale = np.full(2 * n, np.inf)
        for node, film in zip(system.bearing_nodes, system.films, strict=True):
            scale[4 * node : 4 * node + 2] = film.clearance
        self.scale = scale
        # journal (u_x, u_y) of every bearing, in the order of the films (the order of
        # the simulation's sections)
        self._journal = np.array([4 * node + k for node in system.bearing_nodes for k in (0, 1)])
        self._modes: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._cb: dict[float, CraigBampton] = {}

    def point(self, p: float) -> tuple[float, float | None]:
        """(speed, unbalance) at parameter ``p``."""
        return (p, self.unbalance) if self.parameter == "speed" else (self.speed, p)

    def orbit(self, p: float) -> OperatingPoint:
        """The harmonic-balance orbit and its multipliers at ``p`` (cached)."""
        if p not in self._orbits:
            speed, unbalance = self.point(p)
            op = solve_operating_point(self.system, speed, unbalance, initial=self.warm)
            if not op.success and self.warm is not None:
                op = solve_operating_point(self.system, speed, unbalance)
            if not op.success:
                raise RuntimeError(f"no orbit at parameter {p:.6g}: {op.message}")
            self._orbits[p] = op
        return self._orbits[p]

    def fixed_point(self, p: float) -> np.ndarray:
        """The orbit's state ``(x, v)`` (2N,) at ``t = 0``."""
        op = self.orbit(p)
        speed, _ = self.point(p)
        nh = (op.harmonics.shape[0] - 1) // 2
        e0 = synthesis_matrix(nh, np.zeros(1))
        x0 = (e0 @ op.harmonics)[0]
        v0 = (e0 @ (speed * nabla_matrix(nh) @ op.harmonics))[0]
        return np.concatenate([x0, v0])

    def critical_mode(self, p: float) -> tuple[complex, np.ndarray]:
        """The critical Floquet multiplier at ``p`` and its eigenvector (2N,) complex in
        the full state ``(x, v)``, scaled so that its largest entry is real and 1.

        From the monodromy of the Craig-Bampton model (:data:`KICK_SAMPLES`
        exponentials; its eigenvector is the state at ``-T / (2 n)``), expanded; cached."""
        mu, vecs, _ = self.floquet(p)
        return complex(mu[0]), self._expand(p, vecs[:, 0])

    def floquet(self, p: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The monodromy's multipliers (2m,) by decreasing modulus, its right
        eigenvectors (2m, 2m) in the Craig-Bampton state and the projection (2m, 2N) of
        a full state onto them (the rows of ``V^-1`` composed with the mass-weighted
        left inverse of the reduction: modal coordinates); cached."""
        if p not in self._modes:
            self._modes[p] = self._floquet(p)
        return self._modes[p]

    def _expand(self, p: float, vec: np.ndarray) -> np.ndarray:
        """A Craig-Bampton state vector (2m,) as a full one (2N,), its largest entry 1."""
        t = self._cb[p].transformation
        m = t.shape[1]
        z = np.concatenate([t @ vec[:m], t @ vec[m:]])
        return z / z[np.argmax(np.abs(z))]

    def _floquet(self, p: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        system = self.system
        op = self.orbit(p)
        speed, _ = self.point(p)
        settings = system.config.solver
        n_int = system.rotor.n_dof - system.nl_dofs.size
        modes = n_int if settings.floquet_modes is None else min(settings.floquet_modes, n_int)
        cb = craig_bampton(system.linear(speed), system.nl_dofs, modes)
        self._cb[p] = cb
        fl = floquet_hbm(
            cb.system,
            system.forces(speed),
            np.arange(system.nl_dofs.size),
            op.harmonics[:, system.nl_dofs],
            speed,
            max(settings.floquet_samples or settings.samples, KICK_SAMPLES),
        )
        assert fl.monodromy is not None
        mu, vecs = np.linalg.eig(fl.monodromy)
        order = np.argsort(-np.abs(mu), kind="stable")
        mu, vecs = mu[order], vecs[:, order]
        t, mass = cb.transformation, system.rotor.M
        left = np.linalg.solve(t.T @ mass @ t, t.T @ mass)  # q = left x (exact on span T)
        inv = np.linalg.inv(vecs)
        m = t.shape[1]
        project = np.concatenate([inv[:, :m] @ left, inv[:, m:] @ left], axis=1)
        return mu, vecs, project

    def modal_coordinates(self, p: float, kind: str, settings: IntegrationSettings
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Real modal coordinates of the section states at ``p``: the critical mode(s)
        and the slow ones, the modes next in modulus that a transient of
        ``settings.n_fit`` revolutions does not shed (``|rho| ** n_fit >
        settings.slow_decay``; at most ``settings.max_slow`` coordinates).

        A complex pair ``v, conj(v)`` gives the coordinates ``(a, b)`` of
        ``z - z* = a Re v + b Im v + ...``, a real mode its amplitude along ``v``; each
        ``v`` scaled so that the largest journal entry of ``Re v`` is 1 clearance
        (coordinates in clearances).

        Returns:
            the projection (dim, 2N) (``coords = (z - z*) @ projection.T``), the
            critical direction ``Re v`` (2N,) so scaled, and the linear map (dim, dim)
            in these coordinates (block diagonal: ``[[Re mu, Im mu], [-Im mu, Re mu]]``
            for a pair, ``mu`` for a real mode).

        Raises:
            ValueError: the critical multiplier is not of ``kind``, or no spectral gap:
                the first mode left out has ``|rho| ** n_fit > settings.manifold_decay``.
        """
        mu, vecs, project = self.floquet(p)
        j = self._journal
        taken: set[int] = set()
        rows, mults, direction = [], [], None
        n_crit = 2 if kind == "neimark-sacker" else 1
        for k in range(mu.size):
            if k in taken:
                continue
            pair = abs(mu[k].imag) > 1e-8 * abs(mu[k])
            if pair:
                k = k if mu[k].imag > 0 else int(np.argmin(np.abs(mu - mu[k].conjugate())))
                taken.add(int(np.argmin(np.abs(mu - mu[k].conjugate()))))
            taken.add(k)
            size = 2 if pair else 1
            if not rows:  # the critical mode
                if size != n_crit:
                    raise ValueError(f"the critical multiplier {mu[k]:.4f} is not that of a "
                                     f"{kind} point")
            elif abs(mu[k]) ** settings.n_fit <= settings.slow_decay:
                break
            elif len(rows) + size > n_crit + settings.max_slow:
                if abs(mu[k]) ** settings.n_fit > settings.manifold_decay:
                    raise ValueError(
                        f"no spectral gap for a fit: the modulus {abs(mu[k]):.4f} of the next "
                        f"multiplier leaves {abs(mu[k]) ** settings.n_fit:.2g} of its transient "
                        f"after {settings.n_fit} revolutions (> {settings.manifold_decay:g}) and "
                        f"{settings.max_slow} slow coordinates are fitted already")
                break
            v = self._expand(p, vecs[:, k])
            alpha = np.max(np.abs(v[j].real / self.scale[j]))
            # coordinate of v / alpha: xi alpha, with the largest-entry phase of _expand
            t = self._cb[p].transformation
            m = t.shape[1]
            full = np.concatenate([t @ vecs[:m, k], t @ vecs[m:, k]])
            factor = full[np.argmax(np.abs(full))] * alpha
            row = factor * project[k]
            if pair:
                rows += [2.0 * row.real, -2.0 * row.imag]
                mults.append(np.array([[mu[k].real, mu[k].imag], [-mu[k].imag, mu[k].real]]))
            else:
                rows.append(row.real)
                mults.append(np.array([[mu[k].real]]))
            if direction is None:
                direction = v.real / alpha
        assert direction is not None
        return np.array(rows), direction, sla.block_diag(*mults)

    def critical_kick(self, p: float, amplitude: float) -> np.ndarray:
        """State offset (2N,) along the critical Floquet eigenvector at ``p`` (its real
        part), its largest journal displacement ``amplitude`` clearances."""
        return kick_along(self.critical_mode(p)[1], self._journal, self.scale, amplitude)

    def poincare(self, p: float, z0: np.ndarray, n: int) -> np.ndarray:
        """``n`` revolutions from ``z0`` in one continuous integration: the states
        (n + 1, 2N) at ``t = k T``.

        Raises:
            WallContact: the run touched the bearing wall.
        """
        speed, unbalance = self.point(p)
        nd = self.system.rotor.n_dof
        z0 = np.asarray(z0, dtype=float)
        sim = simulate(self.system, speed, unbalance, revolutions=n,
                       steps_per_revolution=self.steps, state0=(z0[:nd], z0[nd:]),
                       tol=self.newton_tol)
        self.revolutions += n
        if not sim.success:
            raise WallContact(p, sim.message)
        assert sim.section_states is not None
        return sim.section_states

    def trajectory(self, p: float, z0: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` revolutions from ``z0`` in one continuous integration: the journal
        section points (n + 1, 2 nb) / C and the final state (2N,).

        Raises:
            WallContact: the run touched the bearing wall.
        """
        states = self.poincare(p, z0, n)
        return self.journals(states), states[-1]

    def contact_margin(self, p: float) -> float:
        """Smallest film of the orbit at ``p`` above the contact gap (plain film minus
        the texture's contact gap), over the bearings, clearances."""
        op = self.orbit(p)
        amps = orbit_amplitudes(self.system, op.harmonics, self.point(p)[0])
        return min(b.h_min - film.texture.contact_gap
                   for b, film in zip(amps.bearings, self.system.films, strict=True))

    def journals(self, points: np.ndarray) -> np.ndarray:
        """Journal displacements / C of section states, (n, 2N) -> (n, 2 nb)."""
        return points[:, self._journal] / self.scale[self._journal]


def rotor_ns_criticality(
    section: RotorSection,
    boundary: float,
    side: float,
    delta: float,
    settings: IntegrationSettings | None = None,
    *,
    hysteresis: bool = True,
    kind: str = "neimark-sacker",
    settle: bool = True,
) -> RotorCriticality:
    """Classify the boundary ``boundary`` of ``section``'s parameter by time integration.

    With ``settings.fit`` the normal form fitted to a transient at ``p* + side delta``
    decides a supercritical boundary (:func:`rotor_transient_criticality`); anything
    else (a positive coefficient, a check run that disagrees, a fit that fails) goes
    to the settled runs at ``delta`` and ``4 delta``, which also give the hysteresis.

    Args:
        section: the rotor's Poincare map.
        boundary: ``p*``; side: ``+1`` if the orbit is unstable for ``p > p*``.
        delta: the first offset (e.g. from :func:`offset_for_growth`).
        settings: integration and decision settings.
        hysteresis: step back into the stable side when subcritical.
        kind: ``'neimark-sacker'`` or ``'flip'`` (the normal form fitted).
        settle: go on to the settled runs where the fit does not decide (else the
            verdict is ``'undetermined'`` with the fit's evidence).
    """
    s = settings or IntegrationSettings()
    t0 = time.perf_counter()
    p1 = boundary + side * delta
    common = dict(parameter=section.parameter, boundary=boundary, side=side, delta=delta)
    fit, fit_note = None, ""
    if s.fit:
        try:
            fit, journals = rotor_transient_criticality(section, p1, kind, s)
        except WallContact as err:
            fit_note = f"fit run: left for the bearing wall ({err}); "
        except ValueError as err:  # e.g. a real critical multiplier at a Neimark-Sacker
            fit_note = f"normal-form fit failed: {err}; "
        else:
            if fit.criticality == "supercritical":
                return RotorCriticality(
                    criticality="supercritical", result=None,
                    moduli=np.array([abs(section.critical_mode(p1)[0])]),
                    sections=journals, revolutions=section.revolutions,
                    wall_s=time.perf_counter() - t0, fit=fit,
                    method="normal form of the transient", **common)
            fit_note = f"normal form of the transient {fit.criticality}: {fit.note}; "
    if not settle:
        return RotorCriticality(
            criticality="undetermined", result=None,
            moduli=np.array([abs(section.critical_mode(p1)[0])]), revolutions=section.revolutions,
            wall_s=time.perf_counter() - t0, note=fit_note.removesuffix("; "), fit=fit,
            method="normal form of the transient", **common)
    kick = section.critical_kick(p1, s.kick)
    moduli = np.array(
        [section.orbit(boundary + side * k * delta).spectral_radius for k in (1.0, 4.0)]
    )
    try:
        res = ns_criticality(
            section.poincare,
            section.fixed_point,
            boundary,
            side,
            delta,
            kick,
            section.scale,
            n_transient=s.n_transient,
            n_keep=s.n_keep,
            settle_tol=s.settle_tol,
            max_periods=s.max_periods,
            hysteresis_step=delta if hysteresis else None,
            max_steps=s.hysteresis_steps if hysteresis else 0,
            collapse=s.collapse,
            departure=s.departure,
        )
    except WallContact as err:
        margin = section.contact_margin(err.p)
        far = margin >= s.contact_margin
        return RotorCriticality(
            criticality="subcritical" if far else "undetermined",
            result=None,
            moduli=moduli,
            revolutions=section.revolutions,
            wall_s=time.perf_counter() - t0,
            note=f"{fit_note}left for the bearing wall: {err}" + (
                "" if far else f"; but the orbit itself is only {margin:.3g} C from contact "
                f"(< {s.contact_margin:g} C): reaching it is no evidence of a distant motion"),
            fit=fit,
            **common,
        )
    return RotorCriticality(
        criticality=res.criticality,
        result=res,
        moduli=moduli,
        sections=tuple(section.journals(sec) for sec in res.sections),
        revolutions=section.revolutions,
        wall_s=time.perf_counter() - t0,
        note=fit_note + ("" if res.criticality != "undetermined"
                         else _why_undetermined(res, s, section.journals(kick[None])[0])),
        fit=fit,
        **common,
    )


def rotor_transient_criticality(
    section: RotorSection, p: float, kind: str, settings: IntegrationSettings
) -> tuple[TransientCriticality, tuple[np.ndarray, ...]]:
    """The normal form of the rotor's section map at ``p`` fitted to a transient.

    The coordinates are the modal ones of :meth:`RotorSection.modal_coordinates`: the
    critical mode(s) and the slow modes next in modulus (left-eigenvector projections
    of the full section state, in clearances), so that the slow modes' transient is
    fitted, not mistaken for the centre manifold's dynamics, and eliminated by the
    normal form (:func:`~texstab.hbm.criticality.fit_section_map`).  The runs start on
    the orbit kicked along the critical eigenvector (``Re v``, ``settings.fit_kick``
    clearances): the slow modes are then excited at second order only.  Each run is one
    continuous integration.

    Returns:
        the verdict and the journal section points (n + 1, 2 nb) / C of its runs.

    Raises:
        ValueError: no spectral gap (see :meth:`RotorSection.modal_coordinates`), or
            the fit failed.
        WallContact: a run touched the wall.
    """
    project, direction, linear = section.modal_coordinates(p, kind, settings)
    z_star = section.fixed_point(p)
    # the time integration's own fixed point (the harmonic balance's orbit is one of a
    # truncated Fourier series, the integrator's one of a discrete map: ~1e-4 C apart):
    # one Newton step on one revolution from the orbit, with the Floquet linear part
    step = (section.poincare(p, z_star, 1)[1] - z_star) @ project.T
    centre = np.linalg.solve(np.eye(linear.shape[0]) - linear, step)
    runs: list[np.ndarray] = []

    def trajectory(z0: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        states = section.poincare(p, z0, n)
        runs.append(section.journals(states))
        return (states - z_star) @ project.T - centre, states[-1]

    res = transient_criticality(
        trajectory, z_star, settings.fit_kick * direction, kind, n_fit=settings.n_fit,
        n_check=settings.n_check, n_keep=settings.check_keep, check_tol=settings.check_tol,
        linear=linear, centred=True)
    return res, tuple(runs)


def _why_undetermined(res: NSCriticality, s: IntegrationSettings, kick: np.ndarray) -> str:
    """Why :func:`~texstab.hbm.criticality.ns_criticality` said undetermined (``kick``:
    the journal offsets / C of the kick, the size its departure test uses)."""
    if max(sec.shape[0] for sec in res.sections) - 1 >= s.max_periods:
        return f"a run did not settle within {s.max_periods} revolutions"
    if np.min(res.distances) <= s.departure * float(np.linalg.norm(kick)):
        return (f"a run did not leave the orbit (settled distance {np.min(res.distances):.3g} "
                f"C <= {s.departure:g} x the kick {float(np.linalg.norm(kick)):.3g} C)")
    return f"ratio {res.ratio:.3g} above the supercritical range (small torus, then a jump)"
