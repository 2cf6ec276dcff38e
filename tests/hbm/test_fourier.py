"""Fourier operators against closed forms and numpy.fft."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from texstab.hbm.fourier import (
    FourierBasis,
    amplitudes,
    analyse_fft,
    from_complex,
    harmonic_orders,
    synthesise_fft,
    to_complex,
)


def test_synthesis_matches_cosine_sine_series():
    basis = FourierBasis(3, 16)
    x = np.array([0.5, 1.0, -2.0, 0.0, 0.3, 0.1, 0.0])  # X0, c1, s1, c2, s2, c3, s3
    tau = 2 * np.pi * np.arange(16) / 16
    expected = 0.5 + np.cos(tau) - 2 * np.sin(tau) + 0.3 * np.sin(2 * tau) + 0.1 * np.cos(3 * tau)
    np.testing.assert_allclose(basis.to_time(x), expected, atol=1e-14)


def test_time_derivative_matches_analytic_derivative():
    w = 3.0
    basis = FourierBasis(2, 9)
    x = np.array([0.0, 1.0, 0.5, -0.2, 0.7])
    t = basis.phases / w
    dx = w * (-np.sin(w * t) + 0.5 * np.cos(w * t)) + 2 * w * (
        0.2 * np.sin(2 * w * t) + 0.7 * np.cos(2 * w * t)
    )
    np.testing.assert_allclose(basis.to_time_derivative(x, w), dx, atol=1e-13)


def test_analysis_inverts_synthesis_at_minimum_sampling():
    basis = FourierBasis(4, 9)
    np.testing.assert_allclose(basis.analysis @ basis.synthesis, np.eye(9), atol=1e-13)


def test_aliasing_guard():
    with pytest.raises(ValueError, match="aliasing"):
        FourierBasis(4, 8)


@settings(max_examples=30, deadline=None)
@given(
    nh=st.integers(0, 6),
    extra=st.integers(0, 9),
    seed=st.integers(0, 2**31 - 1),
)
def test_dense_and_fft_routes_agree(nh, extra, seed):
    rng = np.random.default_rng(seed)
    nt = 2 * nh + 1 + extra
    basis = FourierBasis(nh, nt)
    x = rng.normal(size=(2 * nh + 1, 3))
    samples = basis.to_time(x)
    np.testing.assert_allclose(synthesise_fft(x, nt), samples, atol=1e-12)
    np.testing.assert_allclose(basis.to_harmonics(samples), x, atol=1e-12)
    np.testing.assert_allclose(analyse_fft(samples, nh), x, atol=1e-12)


def test_complex_convention_round_trip_and_amplitude():
    x = np.array([[1.0], [3.0], [4.0]])
    z = to_complex(x)
    np.testing.assert_allclose(z[:, 0], [1.0, 3.0 - 4.0j])
    np.testing.assert_allclose(from_complex(z), x)
    np.testing.assert_allclose(amplitudes(x), [[5.0]])
    np.testing.assert_array_equal(harmonic_orders(2), [0, 1, 1, 2, 2])
