"""The compiled film kernels (texstab/film/kernels.py) against the reference definitions.

The references are independent of the kernels: the whole-array numpy definitions of the
operator (``reference_coefficients``), the lock-step active-set LCP on the generic
``active_set_lcp`` with LAPACK ``dpbsv`` (``reference_solve_states``) and the adjoint
Jacobians on ``dpbtrs`` (``reference_jacobians``), and scipy's banded Cholesky for the
band solvers. Every LCP test runs on both linear solvers of the kernel, the band Cholesky
and the sparse nested-dissection Cholesky. Random journal states, rates, textures, edge
pressures and rotation signs.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg as sl

from texstab.film import kernels
from texstab.film.cell import tabulated_texture
from texstab.film.flow_factors import Texture
from texstab.film.mesh import FilmMesh
from texstab.film.reynolds import (
    FaceCoefficients,
    FaceOperator,
    coefficients,
    reference_coefficients,
)
from texstab.film.reynolds_lcp import (
    forces,
    jacobians,
    reference_jacobians,
    reference_solve_states,
    solve_states,
)
from texstab.film.sparse_cholesky import SparseCholesky, mesh_analysis, with_faces

RTOL = 1e-12  # relative to the largest entry: round-off of a different operation order


def close(a, b, rtol=RTOL) -> None:
    scale = max(float(np.max(np.abs(b))), 1e-300)
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale)


def random_states(rng, s: int) -> tuple[np.ndarray, np.ndarray]:
    """States (S, 4) with eccentricities up to 0.6 (the film never touches a texture of
    amplitude <= 0.3) and rates (S, 4)."""
    ecc = rng.uniform(0.0, 0.45, s)
    phi = rng.uniform(0.0, 2 * np.pi, s)
    tilt = rng.uniform(-0.25, 0.25, (s, 2))
    e = np.column_stack([ecc * np.cos(phi), ecc * np.sin(phi), tilt])
    return e, rng.normal(0.0, 0.3, (s, 4))


@pytest.fixture(scope="module")
def operator() -> FaceOperator:
    return FaceOperator.build(FilmMesh.build(24, 8), 0.25)


@pytest.fixture(scope="module", params=["band", "sparse"])
def factor(request, operator) -> SparseCholesky | None:
    """The kernel's linear solver: the band Cholesky (None) or the sparse
    nested-dissection Cholesky (its analysis for the operator's mesh)."""
    if request.param == "band":
        return None
    return with_faces(mesh_analysis(24, 8), operator.inner_a, operator.inner_b)


TEXTURES = {
    "smooth": Texture(),
    "transverse": Texture("transverse", 0.3),
    "longitudinal": Texture("longitudinal", 0.3),
}


@pytest.fixture(scope="module")
def tabulated(tmp_path_factory) -> Texture:
    path = tmp_path_factory.mktemp("cells")
    return tabulated_texture("sinusoid_transverse", 0.3, cache_dir=path, n_cell=16, count=24)


@pytest.mark.parametrize("kind", [*TEXTURES, "tabulated"])
@pytest.mark.parametrize(("sign", "p_a"), [(1.0, 0.02), (-1.0, 0.0)])
@pytest.mark.parametrize("derivatives", [True, False])
def test_coefficients_equal_reference(operator, tabulated, kind, sign, p_a, derivatives):
    texture = tabulated if kind == "tabulated" else TEXTURES[kind]
    e, edot = random_states(np.random.default_rng(1), 6)
    got = coefficients(operator, texture, e, edot, sign, p_a, derivatives)
    ref = reference_coefficients(operator, texture, e, edot, sign, p_a, derivatives)
    for name, a, b in zip(FaceCoefficients._fields, got, ref, strict=True):
        if b is None or isinstance(b, float):
            assert a == b, name
        else:
            assert a.shape == b.shape, name
            close(a, b)


@pytest.mark.parametrize("kind", list(TEXTURES))
@pytest.mark.parametrize("start", ["full", "random", "converged"])
def test_lcp_and_jacobians_equal_reference(operator, factor, kind, start):
    rng = np.random.default_rng(2)
    e, edot = random_states(rng, 8)
    coef = coefficients(operator, TEXTURES[kind], e, edot, 1.0, 0.01, True)
    ref_coef = reference_coefficients(operator, TEXTURES[kind], e, edot, 1.0, 0.01, True)
    act = np.ones((8, operator.n), dtype=bool)
    if start != "full":
        act = rng.random((8, operator.n)) < 0.7
    if start == "converged":
        act = reference_solve_states(operator, ref_coef, act, 1e-10, 50).active
    got = solve_states(operator, coef, act, 1e-10, 50, factor=factor)
    ref = reference_solve_states(operator, ref_coef, act, 1e-10, 50)
    assert got.converged.all() and ref.converged.all()
    np.testing.assert_array_equal(got.active, ref.active)
    np.testing.assert_array_equal(got.iterations, ref.iterations)
    if start == "converged":
        assert (got.iterations == 1).all()
    close(got.p, ref.p)
    assert (got.p >= 0).all() and not got.p[~got.active].any()
    for a, b in zip(jacobians(operator, got), reference_jacobians(operator, ref), strict=True):
        close(a, b, 1e-10)


def nearby_sets(operator, texture, e, edot, sign, rng, spread=0.04):
    """Converged sets of states near ``e`` (the warm starts of a Newton iteration): the
    LCP from them moves a few nodes."""
    near = e + rng.normal(0.0, spread, e.shape) * [1, 1, 0.5, 0.5]
    coef = reference_coefficients(operator, texture, near, edot, sign, 0.01, False)
    full = np.ones((e.shape[0], operator.n), dtype=bool)
    return reference_solve_states(operator, coef, full, 1e-10, 50).active


@pytest.mark.parametrize("kind", [*TEXTURES, "tabulated"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("columns", [0, 3, 8, 1000])
def test_capacitance_updates_equal_reference(operator, factor, tabulated, kind, sign, columns):
    """The LCP with capacitance corrections of the first factor (at most ``columns``
    nodes away from the factorised set; 0: a factorisation per iteration) gives the
    reference iterates, pressures and adjoint Jacobians, from warm and full starts."""
    texture = tabulated if kind == "tabulated" else TEXTURES[kind]
    rng = np.random.default_rng(7)
    e, edot = random_states(rng, 10)
    act = nearby_sets(operator, texture, e, edot, sign, rng)
    act[0] = True  # a full start: K = the whole cavitated set
    coef = coefficients(operator, texture, e, edot, sign, 0.01, True)
    ref_coef = reference_coefficients(operator, texture, e, edot, sign, 0.01, True)
    got = solve_states(operator, coef, act, 1e-10, 50, columns=columns, factor=factor)
    ref = reference_solve_states(operator, ref_coef, act, 1e-10, 50)
    assert got.converged.all() and ref.converged.all()
    np.testing.assert_array_equal(got.active, ref.active)
    np.testing.assert_array_equal(got.iterations, ref.iterations)
    assert (got.iterations > 1).sum() >= 5  # the sets do move
    if columns == 0:
        np.testing.assert_array_equal(got.factorisations, got.iterations)
    if columns == 1000:
        assert (got.factorisations == 1).all()
    close(got.p, ref.p)
    for a, b in zip(jacobians(operator, got), reference_jacobians(operator, ref), strict=True):
        close(a, b, 1e-10)


def test_capacitance_jacobians_match_finite_differences(operator, factor):
    """Jacobians of states whose final set is reached by capacitance corrections (one
    factorisation, of a set several nodes away) against central differences of the
    forces at that set (the steps keep it)."""
    rng = np.random.default_rng(8)
    texture = TEXTURES["transverse"]
    e, edot = random_states(rng, 6)
    act = nearby_sets(operator, texture, e, edot, 1.0, rng)
    coef = coefficients(operator, texture, e, edot, 1.0, 0.01, True)
    st = solve_states(operator, coef, act, 1e-10, 50, columns=1000, factor=factor)
    assert st.converged.all() and (st.factorisations == 1).all()
    assert ((st.active != act).sum(axis=1) >= 2).sum() >= 3
    d_de, d_dedot = jacobians(operator, st)
    h = 1e-6

    def force(ee, dd):
        c = coefficients(operator, texture, ee, dd, 1.0, 0.01, False)
        out = solve_states(operator, c, st.active, 1e-10, 1, factor=factor)
        assert out.converged.all()  # the same set: the differences are of one smooth map
        return forces(operator, out)

    for k in range(4):
        step = np.zeros(4)
        step[k] = h
        fd_e = (force(e + step, edot) - force(e - step, edot)) / (2 * h)
        fd_d = (force(e, edot + step) - force(e, edot - step)) / (2 * h)
        # measured: at most 3.9e-9 of the largest entry (the differences' round-off)
        np.testing.assert_allclose(d_de[:, :, k], fd_e, rtol=0, atol=5e-8 * np.abs(fd_e).max())
        np.testing.assert_allclose(d_dedot[:, :, k], fd_d, rtol=0,
                                   atol=5e-8 * np.abs(fd_d).max())  # fmt: skip


def test_unconverged_lcp_reports_like_reference(operator, factor):
    """A one-solve budget from a full film: same sets, iterations and violation."""
    e, edot = random_states(np.random.default_rng(3), 5)
    e[:, 0] += 0.2  # every state cavitates
    coef = coefficients(operator, Texture(), e, edot, 1.0, 0.0, False)
    full = np.ones((5, operator.n), dtype=bool)
    got = solve_states(operator, coef, full, 1e-10, 1, factor=factor)
    ref = reference_solve_states(operator, coef, full, 1e-10, 1)
    assert not got.converged.any()
    np.testing.assert_array_equal(got.active, ref.active)
    close(got.violation, ref.violation)
    close(got.p, ref.p)


def test_band_solvers_equal_scipy():
    rng = np.random.default_rng(4)
    n, kd = 60, 7
    a = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - kd), i):
            if rng.random() < 0.6:
                a[i, j] = a[j, i] = -rng.random()
    np.fill_diagonal(a, np.abs(a).sum(axis=1) + 0.1)
    ab = np.zeros((n, kd + 1))  # lower band storage, C order
    for k in range(kd + 1):
        ab[: n - k, k] = np.diag(a, -k)
    lower = np.ascontiguousarray(ab.T)
    work = kernels._scratch()
    fac = ab.copy()
    assert kernels.band_cholesky(fac, work) == 0
    ref = sl.cholesky_banded(lower, lower=True)
    valid = np.arange(kd + 1)[None, :] < (n - np.arange(n))[:, None]
    close(fac[valid], ref.T[valid])
    chol = np.linalg.cholesky(a)
    x = rng.normal(size=(n, 6))
    y = x.copy()
    kernels.band_forward(fac, y, 1, 0)  # columns 1..4 in one sweep, the others untouched
    close(y[:, 1:5], sl.solve_triangular(chol, x[:, 1:5], lower=True), 1e-11)
    np.testing.assert_array_equal(y[:, [0, 5]], x[:, [0, 5]])
    kernels.band_backward(fac, y, 1)
    close(y[:, 1:5], np.linalg.solve(a, x[:, 1:5]), 1e-11)
    x[:17] = 0.0  # a sparse right-hand side: the forward sweep starts at its first nonzero
    y = x.copy()
    kernels.band_forward(fac, y, 2, 17)
    kernels.band_backward(fac, y, 2)
    close(y[:, 2:], np.linalg.solve(a, x[:, 2:]), 1e-11)
    y = x[:, 0].copy()
    kernels.band_forward1(fac, y, work)
    close(y, sl.solve_triangular(chol, x[:, 0], lower=True), 1e-11)
    kernels.band_backward1(fac, y, work)
    close(y, np.linalg.solve(a, x[:, 0]), 1e-11)
    bad = ab.copy()
    bad[5, 0] = -1.0
    assert kernels.band_cholesky(bad, work) == 6  # LAPACK's info: the failing minor


def test_indefinite_matrix_is_an_error(operator, factor):
    e, edot = random_states(np.random.default_rng(5), 2)
    coef = coefficients(operator, Texture(), e, edot, 1.0, 0.0, False)
    broken = coef._replace(diag=-coef.diag)
    kind = "banded" if factor is None else "sparse"
    with pytest.raises(np.linalg.LinAlgError, match=f"{kind} Cholesky failed"):
        full = np.ones((2, operator.n), dtype=bool)
        solve_states(operator, broken, full, 1e-10, 5, factor=factor)


def test_missing_numba_is_an_error_not_a_slow_path():
    """Without numba, importing the film package fails (no numpy fallback is used)."""
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "try:\n    import texstab.film\nexcept ImportError as exc:\n    print('ImportError', exc)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("ImportError") and "numba" in out.stdout
