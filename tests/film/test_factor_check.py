"""The flow factors of a texture from cell problems, spline table and closed form
(texstab.film.factor_check, ``texstab flow-factors``)."""

from __future__ import annotations

import numpy as np
import pytest

from texstab.film.factor_check import FactorSources


def test_transverse_cells_and_table_match_the_paper_closed_form(tmp_path) -> None:
    """Transverse sinusoid hr/C = 0.5 on a 32 x 32 cell: the cell problems and the table
    both give paper Table 1's A11 = 2 (h^2 - 1/4)^(5/2) / (2 h^2 + 1/4) (written here
    from the paper), to 1e-5 away from contact."""
    src = FactorSources.build("transverse", 0.5, n_cell=32, cache_dir=tmp_path)
    assert src.shape_name == "sinusoid_transverse" and src.closed_kind == "transverse"
    assert src.contact_gap == pytest.approx(0.5)
    h = np.linspace(0.6, 2.0, 8)
    cmp = src.compare(h)
    a11 = 2 * (h**2 - 0.25) ** 2.5 / (2 * h**2 + 0.25)
    np.testing.assert_allclose(cmp.closed_form["a11"], a11, rtol=1e-12)
    np.testing.assert_allclose(cmp.cell["a11"], a11, rtol=1e-5)
    np.testing.assert_allclose(cmp.table["a11"], a11, rtol=1e-5)
    assert max(cmp.errors["cell_vs_closed_form"].values()) < 1e-5
    # the per-point maxima and the per-factor maxima are the same numbers, grouped apart
    assert cmp.table_vs_cell.max() == max(cmp.errors["table_vs_cell"].values())
    assert cmp.cell_vs_closed_form.max() == max(cmp.errors["cell_vs_closed_form"].values())


def test_cell_shapes_without_closed_form_and_range_checks(tmp_path) -> None:
    src = FactorSources.build("dimples", 0.4, {"radius": 0.25}, n_cell=16, cache_dir=tmp_path)
    cmp = src.compare()
    assert cmp.closed_form is None and cmp.cell_vs_closed_form is None
    assert cmp.errors["cell_vs_closed_form"] is None and cmp.h0.size == 25
    assert cmp.h0[0] == src.table.contact_gap
    np.testing.assert_allclose(cmp.cell["a11"], cmp.cell["a22"], rtol=1e-10)  # isotropic
    with pytest.raises(ValueError, match="the table covers"):
        src.compare([1.0, 5.0])  # the table ends at 2.05
    with pytest.raises(ValueError):
        FactorSources.build("chevrons", 0.4, n_cell=16)

