"""Generic harmonic balance (AFT, exact condensation, Newton) and Floquet stability.

Knows nothing of bearings or rotors: any ``M x'' + C x' + K x = f_ext + f_nl``
with an autonomous nonlinear force on a subset of DOFs: :func:`solve_hbm`, Floquet
multipliers (:func:`floquet_hbm`, :func:`floquet_hill`), pseudo-arclength
continuation with bifurcation location (:func:`continue_branch`) and the stability
threshold search (:func:`find_threshold`). See ``docs/theory/hbm.md``.
"""

from texstab.hbm.aft import AFTResult, aft
from texstab.hbm.condensation import (
    CondensedSystem,
    SingularDynamicStiffnessError,
    condense,
)
from texstab.hbm.continuation import (
    BifurcationPoint,
    Branch,
    ContinuationOptions,
    continue_branch,
)
from texstab.hbm.floquet import (
    FloquetResult,
    classify_multipliers,
    floquet_from_jacobians,
    floquet_hbm,
    monodromy_exponential,
)
from texstab.hbm.fourier import FourierBasis
from texstab.hbm.hill import floquet_hill, hill_exponents
from texstab.hbm.nonlinear import (
    CallableForce,
    CubicSprings,
    ForceEvaluationError,
    NonlinearForce,
    PolynomialForce,
)
from texstab.hbm.reduction import CraigBampton, craig_bampton
from texstab.hbm.solver import (
    HBMProblem,
    HBMResult,
    Residual,
    build_problem,
    linear_parameter_derivative,
    residual,
    solve_hbm,
)
from texstab.hbm.system import Excitation, LinearSystem
from texstab.hbm.threshold import (
    Evaluation,
    Outcome,
    ThresholdOptions,
    ThresholdResult,
    find_threshold,
)

__all__ = [
    "AFTResult",
    "BifurcationPoint",
    "Branch",
    "CallableForce",
    "CondensedSystem",
    "ContinuationOptions",
    "CraigBampton",
    "CubicSprings",
    "Evaluation",
    "Excitation",
    "FloquetResult",
    "ForceEvaluationError",
    "FourierBasis",
    "HBMProblem",
    "HBMResult",
    "LinearSystem",
    "NonlinearForce",
    "Outcome",
    "PolynomialForce",
    "Residual",
    "SingularDynamicStiffnessError",
    "ThresholdOptions",
    "ThresholdResult",
    "aft",
    "build_problem",
    "classify_multipliers",
    "condense",
    "continue_branch",
    "craig_bampton",
    "find_threshold",
    "floquet_from_jacobians",
    "floquet_hbm",
    "floquet_hill",
    "hill_exponents",
    "linear_parameter_derivative",
    "monodromy_exponential",
    "residual",
    "solve_hbm",
]
