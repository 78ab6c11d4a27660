"""Benchmark B1 (benches/b1/README.md is its spec) as railcrash expresses it, against the
spec's own loop written here in numpy: the same scheme, so the answers agree to round-off."""

from __future__ import annotations

import numpy as np
import pytest

import railcrash

M, N, KU, C = 45_000.0, 8, 1.0e8, 5.0e4


def _envelope(points):
    xs, ys = map(np.array, zip(*points))
    return lambda s: np.where(s > 0, np.interp(s, xs, ys), 0.0)


def spec_loop(fmax: float, v0: float, dt: float, t_end: float = 0.6):
    """B1's loop as its README states it: springs with a memory of their largest
    compression (smax moves first, then the curve or the line from it at 100 kN/mm), the
    coupler damper only while the spring carries force and never pulling, kick then drift.
    Returns the peak coupler forces (every evaluation, the last included), the largest
    compressions, the wall's and the final whole-step velocities."""
    x3 = 0.56 + (fmax - 1.5e6) / 41.614e6
    env_c = _envelope([(0, 0), (0.06, 1e6), (0.061, 1.5e6), (0.56, 1.5e6), (x3, fmax), (x3 + 1, fmax)])
    env_w = _envelope([(0, 0), (0.001, 2.1e6), (0.385, 2.1e6), (1.385, 2.1e6 + 1e8)])
    u, v = np.zeros(N), np.full(N, v0)
    smax, smax_w, peak = np.zeros(N - 1), 0.0, np.zeros(N - 1)

    def forces():
        nonlocal smax_w
        sw = u[0]
        smax_w = max(smax_w, sw)
        fw = float(env_w(sw)) if sw >= smax_w else max(0.0, float(env_w(smax_w)) - KU * (smax_w - sw))
        s = u[1:] - u[:-1]
        np.maximum(smax, s, out=smax)
        fs = np.where(s >= smax, env_c(s), np.maximum(0.0, env_c(smax) - KU * (smax - s)))
        ft = np.where(fs > 0, np.maximum(0.0, fs + C * (v[1:] - v[:-1])), 0.0)
        np.maximum(peak, ft, out=peak)
        f = np.zeros(N)
        f[0] -= fw
        f[:-1] += ft
        f[1:] -= ft
        return f

    f = forces()
    for _ in range(int(round(t_end / dt))):
        v += 0.5 * dt * f / M
        u += dt * v
        f = forces()
        v += 0.5 * dt * f / M
    return peak, smax.copy(), smax_w, v


@pytest.mark.parametrize("fmax, speed", [(4.994e6, 25 / 3.6), (3.5e6, 36 / 3.6)])
def test_b1_in_railcrash_is_the_spec_s_loop_to_round_off(fmax, speed):
    dt = 1e-4  # ten times B1's step: the same scheme, a tenth of the steps
    peak, smax, smax_w, v = spec_loop(fmax, speed, dt)
    sm = railcrash.run(railcrash.presets.b1(buckling_force=fmax, speed=speed, dt=dt)).summary()
    couplers = {c["name"]: c for c in sm["couplers"]}
    names = [f"car{j + 1}-car{j + 2}" for j in range(N - 1)]
    np.testing.assert_allclose([couplers[n]["max_force"] for n in names], peak, rtol=1e-9)
    np.testing.assert_allclose([couplers[n]["max_stroke"] for n in names], smax, rtol=1e-9)
    assert sm["front"]["crush"] == pytest.approx(smax_w, rel=1e-9)
    np.testing.assert_allclose([c["final_velocity"] for c in sm["cars"]], v, rtol=1e-9, atol=1e-9)
    assert abs(sm["energy"]["max_balance_error"]) < 1e-6
