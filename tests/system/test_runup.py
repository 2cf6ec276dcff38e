"""Run-up: the generalized-alpha integrator with a time-varying speed.

Reference (independent of the integrator and of ``unbalance_load``): a Jeffcott
rotor, point mass on an isotropic shaft and a linear bearing spring,
``m z'' + c z' + k z = m e (Omega^2 - i Omega') e^{i phi}`` with ``z = x + i y``,
run through its critical speed ``sqrt(k/m)`` by a linear ramp, integrated by
``solve_ivp`` (DOP853, rtol 1e-10). Peak amplitude and speed of the peak
versus the ramp rate (Lewis 1932: the faster the ramp, the lower and the later
the peak).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from texstab.system.profile import SpeedRamp, parse_ramp
from texstab.system.simulate import integrate, unbalance_load
from texstab.testing import record_validation

MASS, K_SHAFT, K_BEARING, DAMPING, ME = 2.0, 1.5e6, 0.5e6, 80.0, 2e-5
W_N = np.sqrt((K_SHAFT + K_BEARING) / MASS)  # 1000 rad/s


def steady(speed):
    """Steady unbalance response z at t = 0 (phase 0) and its velocity."""
    z = ME * speed**2 / (K_SHAFT + K_BEARING - MASS * speed**2 + 1j * DAMPING * speed)
    return z, 1j * speed * z


def reference(ramp, n_out):
    a = ramp.rate

    def f(t, y):
        w = ramp.start + a * t
        phi = ramp.start * t + 0.5 * a * t * t
        z, v = y[0] + 1j * y[1], y[2] + 1j * y[3]
        force = ME * (w * w - 1j * a) * np.exp(1j * phi)
        acc = (force - DAMPING * v - (K_SHAFT + K_BEARING) * z) / MASS
        return [v.real, v.imag, acc.real, acc.imag]

    z0, v0 = steady(ramp.start)
    t = np.linspace(0, ramp.duration, n_out)
    sol = solve_ivp(f, (0, ramp.duration), [z0.real, z0.imag, v0.real, v0.imag],
                    method="DOP853", rtol=1e-10, atol=1e-14, t_eval=t)
    return t, np.hypot(sol.y[0], sol.y[1])


def integrated(ramp, steps):
    m = MASS * np.eye(2)

    def spring(x, v, w):
        return -K_BEARING * x, -K_BEARING * np.eye(2), np.zeros((2, 2))

    def external(t, w, dw, phi):
        return unbalance_load(np.array([ME, 0.0]), np.array([0.0, ME]), w, dw, phi)

    z0, v0 = steady(ramp.start)
    dt = 2 * np.pi / ramp.max_speed / steps
    n = int(np.ceil(ramp.duration / dt))
    run = integrate(
        m, lambda w: DAMPING * np.eye(2), lambda w: K_SHAFT * np.eye(2), np.array([0, 1]),
        spring, external, ramp, np.array([z0.real, z0.imag]), np.array([v0.real, v0.imag]),
        dt, n, np.array([0, 1]), np.full(2, 1e-6), rho_inf=0.8,
    )
    assert not run.failure
    return run, np.hypot(run.recorded[:, 0], run.recorded[:, 1])


def peak(t, r, ramp):
    """Peak amplitude and the speed at it (parabola through the three largest samples)."""
    i = int(np.argmax(r))
    h = t[i + 1] - t[i]
    r0, r1, r2 = r[i - 1 : i + 2]
    s = 0.5 * (r0 - r2) / (r0 - 2 * r1 + r2)  # vertex offset in steps
    return r1 - 0.25 * (r0 - r2) * s, ramp.speed_at(t[i] + s * h)


@pytest.mark.parametrize("rate", [5e3, 4e4])
def test_run_through_the_critical_speed_matches_solve_ivp(rate):
    ramp = SpeedRamp(500.0, 2000.0, 1500.0 / rate)
    run, r = integrated(ramp, 64)
    t_ref, r_ref = reference(ramp, 20001)
    a_peak, w_peak = peak(run.t, r, ramp)
    a_ref, w_ref = peak(t_ref, r_ref, ramp)
    quasi_static = ME * MASS**-1 * W_N**2 / (DAMPING * W_N) * MASS  # m e w^2 / (c w) at w_n
    err = max(abs(a_peak / a_ref - 1), abs(w_peak / w_ref - 1))
    print(f"rate {rate:g} rad/s^2 (alpha / w_n^2 = {rate / W_N**2:.3f}): peak {a_peak:.4e} m "
          f"at {w_peak:.2f} rad/s; solve_ivp {a_ref:.4e} m at {w_ref:.2f} rad/s; steady peak "
          f"{quasi_static:.4e} m at {W_N:.1f} rad/s; error {err:.2e}")
    assert err < 3e-3  # 64 steps per revolution at 2000 rad/s
    assert w_ref < 0.95 * ramp.stop  # a genuine peak, not the end of the ramp
    assert a_ref < quasi_static and w_ref > W_N  # Lewis: lower and later than steady state
    np.testing.assert_allclose(run.speeds, [ramp.speed_at(t) for t in run.t])
    record_validation(err)


def test_faster_ramps_peak_lower_and_later():
    peaks = []
    for rate in (5e3, 2e4, 8e4):
        ramp = SpeedRamp(500.0, 2000.0, 1500.0 / rate)
        run, r = integrated(ramp, 48)
        peaks.append(peak(run.t, r, ramp))
    amps, speeds = np.array(peaks).T
    assert np.all(np.diff(amps) < 0) and np.all(np.diff(speeds) > 0)


def test_ramp_profile_and_parsing():
    ramp = parse_ramp("1500:3000", 2.0)
    assert ramp.rate == 750.0 and ramp.speed_at(1.0) == 2250.0 and ramp.speed_at(3.0) == 3000.0
    # angle: integral of the speed (trapezoid exact for a linear ramp), continued at stop speed
    t = np.linspace(0, 3.0, 30001)
    w = np.array([ramp.speed_at(x) for x in t])
    integral = np.concatenate([[0], np.cumsum((w[1:] + w[:-1]) / 2 * np.diff(t))])
    np.testing.assert_allclose([ramp.angle_at(x) for x in t], integral, rtol=1e-9, atol=1e-9)
    for bad in ("1500", "a:b", "1500:1500", "0:3000"):
        with pytest.raises(ValueError, match="ramp"):
            parse_ramp(bad, 1.0)
    with pytest.raises(ValueError, match="duration"):
        SpeedRamp(1500.0, 3000.0, 0.0)
