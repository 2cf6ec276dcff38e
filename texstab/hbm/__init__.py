"""Generic harmonic balance (AFT, exact condensation, Newton) and Floquet stability.

Knows nothing of bearings or rotors: any ``M x'' + C x' + K x = f_ext + f_nl``
with an autonomous nonlinear force on a subset of DOFs. See ``docs/theory/hbm.md``.
"""

from texstab.hbm.aft import AFTResult, aft
from texstab.hbm.condensation import (
    CondensedSystem,
    SingularDynamicStiffnessError,
    condense,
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

__all__ = [
    "AFTResult",
    "CallableForce",
    "CondensedSystem",
    "CraigBampton",
    "CubicSprings",
    "Excitation",
    "FloquetResult",
    "ForceEvaluationError",
    "FourierBasis",
    "HBMProblem",
    "HBMResult",
    "LinearSystem",
    "NonlinearForce",
    "PolynomialForce",
    "Residual",
    "SingularDynamicStiffnessError",
    "aft",
    "build_problem",
    "classify_multipliers",
    "condense",
    "craig_bampton",
    "floquet_from_jacobians",
    "floquet_hbm",
    "floquet_hill",
    "hill_exponents",
    "linear_parameter_derivative",
    "monodromy_exponential",
    "residual",
    "solve_hbm",
]
