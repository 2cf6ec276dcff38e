"""The kind of a settled motion, from its Poincare section (one point per forcing period).

Given the last ``n`` section points (``(n, d)``, in a common scale, e.g. journal
displacements over the clearance) and an absolute tolerance ``tol``:

* **periodic** (period 1): every point within ``tol`` of their mean;
* **period-k** (``2 <= k <= max_period``): ``|z_{i+k} - z_i| <= tol`` for all ``i``,
  for the smallest such ``k`` (a period-doubled orbit is ``period-2``);
* **quasi-periodic**: the points fill a closed curve (the section of a torus).
  In the plane of their two principal directions, sorted by their angle about the
  mean, consecutive points lie close together: the largest jump between
  angle-neighbours is below ``curve_tol`` times the section's size, and the
  section is not thicker than ``curve_tol`` times its size off that plane; or,
  when the points are too few to fill the curve near a ``j / k`` resonance (a
  whirl at nearly half the speed: rotation number ~1/2), they drift slowly and
  steadily along ``k`` arcs (:func:`resonant_drift`);
* otherwise **unclassified**: chaotic, a curve that is not star-shaped about its
  mean, or a motion that has not settled (a spiral).

The classification is pure geometry on the points; it is checked in
``tests/hbm/test_motion.py`` against maps with closed-form attractors (logistic
map period-2/4 and chaos, a rotation by an irrational angle on an ellipse) and
a forced oscillator integrated by ``solve_ivp``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KINDS = ("periodic", "period-k", "quasi-periodic", "unclassified")


@dataclass(frozen=True)
class MotionKind:
    """Verdict on a section.

    Attributes:
        kind: ``'periodic'``, ``'period-<k>'``, ``'quasi-periodic'`` or ``'unclassified'``.
        period: ``k`` (1 for periodic), 0 if not periodic.
        size: largest distance of a point from the mean (section units).
        defect: ``max |z_{i+k} - z_i|`` at the period found (or at ``k = 1`` if none).
        curve_jump: largest jump between angle-neighbours / size (NaN-free: ``inf`` if
            not tested).
        near_period: ``k`` of a quasi-periodic motion found by its steady drift near a
            ``j / k`` resonance (0 otherwise).
    """

    kind: str
    period: int
    size: float
    defect: float
    curve_jump: float
    near_period: int = 0


def classify_section(
    points: np.ndarray,
    tol: float,
    *,
    max_period: int = 12,
    curve_tol: float = 0.25,
    drift_tol: float = 0.1,
) -> MotionKind:
    """Classify the settled motion whose section points are ``points`` (n, d), d >= 2.

    Args:
        points: consecutive section points, at least ``2 max_period + 1`` of them for the
            period test, more (>= 40) for the curve test.
        tol: absolute tolerance on a point's repetition (section units).
        max_period: longest period tested.
        curve_tol: quasi-periodic when the largest angle-neighbour jump and the thickness
            are below this fraction of the size.
        drift_tol: largest ``k``-step (fraction of the size) of a steady drift near a
            ``j / k`` resonance (:func:`resonant_drift`).
    """
    z = np.asarray(points, dtype=float)
    if z.ndim != 2 or z.shape[1] < 2 or z.shape[0] < 3:
        raise ValueError("points must be (n, d) with n >= 3 and d >= 2")
    centre = z.mean(axis=0)
    size = float(np.max(np.linalg.norm(z - centre, axis=1)))
    if size <= tol:
        return MotionKind("periodic", 1, size, size, np.inf)
    defects = {}
    for k in range(1, min(max_period, (z.shape[0] - 1) // 2) + 1):
        defects[k] = float(np.max(np.linalg.norm(z[k:] - z[:-k], axis=1)))
        if defects[k] <= tol:
            kind = "periodic" if k == 1 else f"period-{k}"
            return MotionKind(kind, k, size, defects[k], np.inf)
    jump = curve_jump(z)
    if jump <= curve_tol:
        return MotionKind("quasi-periodic", 0, size, defects.get(1, size), jump)
    for k in range(1, min(max_period, (z.shape[0] - 1) // 3) + 1):
        if resonant_drift(z, k, size, drift_tol):
            return MotionKind("quasi-periodic", 0, size, defects[k], jump, near_period=k)
    return MotionKind("unclassified", 0, size, defects.get(1, size), jump)


def resonant_drift(z: np.ndarray, k: int, size: float, drift_tol: float) -> bool:
    """The points drift slowly and steadily along ``k`` arcs: a torus whose rotation
    number is close to ``j / k`` (too few points to fill its curve).

    Every ``k``-step is below ``drift_tol * size``, consecutive ``k``-steps point the
    same way (cosine above 0.9), and the steps do not die out over the window (the
    last third's mean at least half the first third's: a motion settling onto a
    period-``k`` orbit would shrink them geometrically).
    """
    steps = z[k:] - z[:-k]
    norms = np.linalg.norm(steps, axis=1)
    if norms.max() > drift_tol * size or norms.min() == 0.0:
        return False
    a, b = steps[:-k], steps[k:]
    cosine = np.sum(a * b, axis=1) / (norms[:-k] * norms[k:])
    third = max(norms.size // 3, 1)
    return bool(cosine.min() > 0.9 and norms[-third:].mean() >= 0.5 * norms[:third].mean())


def curve_jump(points: np.ndarray) -> float:
    """How far ``points`` are from a closed star-shaped curve: the largest distance
    between angle-neighbours in their principal plane (and the thickness off it), over
    their size; small for a torus section densely filled."""
    z = np.asarray(points, dtype=float)
    d = z - z.mean(axis=0)
    size = float(np.max(np.linalg.norm(d, axis=1)))
    if size == 0.0:
        return 0.0
    _, _, vt = np.linalg.svd(d, full_matrices=False)
    plane = d @ vt[:2].T
    thickness = float(np.max(np.linalg.norm(d - plane @ vt[:2], axis=1))) if z.shape[1] > 2 else 0.0
    order = np.argsort(np.arctan2(plane[:, 1], plane[:, 0]))
    ring = z[order]
    jumps = np.linalg.norm(np.diff(np.vstack([ring, ring[:1]]), axis=0), axis=1)
    return max(float(jumps.max()), thickness) / size
