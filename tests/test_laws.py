"""Properties of the force laws, through the public API (``railcrash.laws``).

Oracles are the reference study's numbers and the closed forms the laws document, never
values read back from the code.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from pydantic import ValidationError

from railcrash import ScenarioError, laws

# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------

REL = 1e-9  # relative tolerance of exact closed forms evaluated in another order


def fl(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def refine(turning: list[float], max_points: int = 400, steps_per_leg: int | None = None) -> np.ndarray:
    """A path through the turning points, each leg cut into small equal steps, at most
    ``max_points`` points in all."""
    legs = list(zip(turning, turning[1:]))
    budget = max(len(legs), max_points - 1)
    per_leg = steps_per_leg or max(1, budget // max(1, len(legs)))
    per_leg = min(per_leg, max(1, budget // max(1, len(legs))))
    path = [turning[0]]
    for a, b in legs:
        path.extend(np.linspace(a, b, per_leg + 1)[1:].tolist())
    return np.asarray(path, dtype=float)


@st.composite
def closed_cycle(draw, lo: float, hi: float) -> np.ndarray:
    """A deflection history starting and ending at 0 with several reversals in [lo, hi]."""
    n = draw(st.integers(2, 7))
    pts = [draw(fl(lo, hi)) for _ in range(n)]
    # Make sure the history really reverses: alternate above/below the previous point.
    turning = [0.0]
    for i, p in enumerate(pts):
        prev = turning[-1]
        if i % 2 == 0:
            p = prev + abs(p - prev) if p != prev else hi
            p = min(p, hi)
        else:
            p = prev - abs(p - prev) if p != prev else lo
            p = max(p, lo)
        turning.append(p)
    turning.append(0.0)
    steps = draw(st.sampled_from([None, None, 3, 10, 30]))
    return refine(turning, steps_per_leg=steps)


def assert_energy_sound(r: laws.LawResponse, path: np.ndarray, what: str = "") -> None:
    """dissipated >= 0, non-decreasing, and the final work at least the final stored energy."""
    fscale = max(float(np.max(np.abs(r.force))), 1.0)
    dscale = max(float(np.max(np.abs(path))), 1e-9)
    tol = 1e-9 * fscale * dscale
    diss = r.dissipated
    assert np.all(np.isfinite(diss)), what
    assert diss.min() >= -tol, f"{what}: negative dissipation {diss.min()} (tol {tol})"
    steps = np.diff(diss)
    i = int(np.argmin(steps)) if steps.size else 0
    assert steps.size == 0 or steps[i] >= -tol, (
        f"{what}: dissipation falls by {-steps[i]} J at step {i + 1} "
        f"(d {path[i]} -> {path[i + 1]}, F {r.force[i]} -> {r.force[i + 1]}), tol {tol}"
    )
    assert r.work[-1] >= r.stored[-1] - tol, f"{what}: work {r.work[-1]} < stored {r.stored[-1]}"


# --------------------------------------------------------------------------------------
# strategies
# --------------------------------------------------------------------------------------


@st.composite
def staged_kwargs(draw, buckling: bool | None = None, tension_failure: bool = True) -> dict:
    x1 = draw(fl(0.005, 0.3))
    f1 = draw(fl(1e4, 3e6))
    eta = draw(fl(0.0, 1.0))
    fct = f1 * draw(fl(1.0, 4.0))  # >= f1 (rounding is monotone)
    lt = draw(fl(0.0, 0.8))
    k3 = draw(fl(1e5, 1e9))
    ku = max(k3, f1 / x1) * draw(fl(1.0, 20.0))
    kt = draw(fl(1e5, 1e9))
    if buckling is None:
        buckling = draw(st.booleans())
    fmax = fct * draw(fl(1.0, 5.0)) if buckling else None
    ff = None
    if tension_failure and draw(st.booleans()):
        ff = draw(fl(1e3, 5e6))
    return dict(
        buffer_stroke=x1,
        buffer_force=f1,
        buffer_hysteresis=eta,
        tube_force=fct,
        tube_stroke=lt,
        rigid_stiffness=k3,
        unloading_stiffness=ku,
        buckling_force=fmax,
        tension_stiffness=kt,
        tension_failure_force=ff,
    )


@st.composite
def crush_laws(draw) -> laws.Crush:
    fp = draw(fl(1e4, 5e6))
    k0 = draw(fl(1e7, 1e10))
    w = draw(st.one_of(st.just(0.0), fl(1e-4, 0.2)))
    # a peak different from the plateau needs a width to fall (or rise) over
    peaks = st.one_of(st.none(), st.just(fp), st.builds(lambda r: fp * r, fl(0.3, 3.0)))
    fpk = draw(peaks if w > 0 else st.one_of(st.none(), st.just(fp)))
    start = (fpk if fpk is not None else fp) / k0 + w
    stroke = start + draw(fl(0.01, 1.0))
    kd = draw(fl(1e5, 1e10))
    base = laws.Crush(
        plateau_force=fp,
        peak_force=fpk,
        peak_width=w,
        stroke=stroke,
        initial_stiffness=k0,
        densification_stiffness=kd,
    )
    if draw(st.booleans()):
        return base
    # An explicit unloading stiffness at least the steepest loading slope (which is what
    # ``None`` documents).
    return base.replace(unloading_stiffness=base.max_stiffness * draw(fl(1.0, 10.0)))


@st.composite
def plastic_curve(draw, monotone: bool = False) -> list[tuple[float, float]]:
    """Through (0, 0), forces >= 0, last segment not falling (non-decreasing if monotone)."""
    n = draw(st.integers(1, 6))
    xs = [0.0]
    for _ in range(n):
        xs.append(xs[-1] + draw(fl(1e-3, 0.2)))
    ys = [0.0]
    for _ in range(n):
        if monotone:
            ys.append(ys[-1] + draw(fl(0.0, 2e6)))
        else:
            ys.append(draw(fl(0.0, 3e6)))
    if ys[-1] < ys[-2]:
        ys[-1] = ys[-2] + draw(fl(0.0, 1e6))
    assume(max(ys) > 0)
    return list(zip(xs, ys))


def max_slope(points: list[tuple[float, float]]) -> float:
    return max(abs((b[1] - a[1]) / (b[0] - a[0])) for a, b in zip(points, points[1:]))


@st.composite
def elastic_curve(draw) -> list[tuple[float, float]]:
    n = draw(st.integers(2, 7))
    x = draw(fl(-0.3, 0.1))
    xs = [x]
    for _ in range(n - 1):
        xs.append(xs[-1] + draw(fl(1e-3, 0.2)))
    ys = [draw(fl(-2e6, 3e6)) for _ in range(n)]
    return list(zip(xs, ys))


@st.composite
def piecewise_laws(draw, rule: str | None = None) -> laws.PiecewiseLinear:
    rule = rule or draw(st.sampled_from(["elastic", "stiffness", "quadratic", "curve"]))
    if rule == "elastic":
        return laws.PiecewiseLinear(points=draw(elastic_curve()), unloading=laws.ElasticUnloading())
    if rule == "stiffness":
        pts = draw(plastic_curve())
        k = max_slope(pts) * draw(fl(1.0, 10.0))
        return laws.PiecewiseLinear(points=pts, unloading=laws.StiffnessUnloading(stiffness=k))
    if rule == "quadratic":
        pts = draw(plastic_curve(monotone=True))
        return laws.PiecewiseLinear(points=pts, unloading=laws.QuadraticUnloading(offset=draw(fl(0.0, 0.95))))
    # curve: the largest non-decreasing function below the loading curve (running minimum
    # from the right), scaled down, shifted right and down: still non-decreasing and below
    # the loading curve everywhere, its extrapolation included.
    pts = draw(plastic_curve())
    ys = [p[1] for p in pts]
    m = [min(ys[i:]) for i in range(len(ys))]
    c = draw(fl(0.0, 1.0))
    shift = draw(fl(0.0, 0.05))
    drop = draw(fl(0.0, 5e5))
    upts = [(p[0] + shift, c * mi - drop) for p, mi in zip(pts, m)]
    k = max(max_slope(pts), max_slope(upts)) * draw(fl(1.0, 10.0))
    return laws.PiecewiseLinear(points=pts, unloading=laws.CurveUnloading(points=upts, stiffness=k))


def law_range(law) -> tuple[float, float]:
    """A deflection range that exercises every stage of the law."""
    if isinstance(law, laws.StagedCoupler):
        end = law.buckling_start if law.buckling_start is not None else law.max_stroke
        return -0.3 * law.buffer_stroke, end * 1.3 + 0.05
    if isinstance(law, laws.Crush):
        return -0.02, law.stroke * 1.3
    if isinstance(law, laws.PiecewiseLinear):
        xs = [p[0] for p in law.points]
        span = xs[-1] - min(xs[0], 0.0)
        return min(xs[0], 0.0) - 0.2 * span, xs[-1] + 0.3 * span
    if isinstance(law, laws.SpringDamper):
        return -0.2, 0.2
    if isinstance(law, laws.BumpStop):
        r = law.gap + law.ramp
        return -1.5 * r - 0.01, 1.5 * r + 0.01
    raise AssertionError(law)


springs = st.builds(laws.SpringDamper, stiffness=fl(0.0, 1e9), damping=fl(0.0, 1e6))
bump_stops = st.builds(laws.BumpStop, gap=fl(0.0, 0.1), stiffness=fl(1e3, 1e9), ramp=fl(0.0, 0.1))
staged_laws = staged_kwargs().map(lambda kw: laws.StagedCoupler(**kw))
axial_laws = st.one_of(
    staged_laws,
    crush_laws(),
    piecewise_laws("elastic"),
    piecewise_laws("stiffness"),
    piecewise_laws("quadratic"),
    piecewise_laws("curve"),
    springs,
    bump_stops,
)


@st.composite
def hinges(draw) -> laws.Hinge:
    # A spring curve of one to three segments with non-decreasing moment.
    angles = np.cumsum(draw(st.lists(fl(1e-3, 0.3), min_size=1, max_size=3)))
    moments = np.cumsum(draw(st.lists(fl(0.0, 1e6), min_size=len(angles), max_size=len(angles))))
    return laws.Hinge(
        spring=[(0.0, 0.0), *zip(angles.tolist(), moments.tolist())],
        friction_arm=draw(fl(0.0, 0.1)),
        friction_stiffness=draw(fl(1e4, 1e10)),
        limit_angle=draw(fl(0.01, 0.5)),
        stop_stiffness=draw(fl(0.0, 1e10)),
    )


def spring_moment(h: laws.Hinge, a):
    """The joint spring's moment from its definition: odd, piecewise linear through the
    points, the last slope past the last point."""
    pts = np.array(h.spring)
    x = np.abs(np.asarray(a, dtype=float))
    last = (pts[-1, 1] - pts[-2, 1]) / (pts[-1, 0] - pts[-2, 0])
    m = np.where(x <= pts[-1, 0], np.interp(x, pts[:, 0], pts[:, 1]), pts[-1, 1] + last * (x - pts[-1, 0]))
    return np.sign(a) * m


frictions = st.builds(laws.Friction, coefficient=fl(0.0, 1.5), slip_velocity=fl(1e-4, 1.0))


# --------------------------------------------------------------------------------------
# 1. worked values of the reference study
# --------------------------------------------------------------------------------------

FCT_KN = 1500.0  # tube force, kN
K3_KN_PER_MM = 41.614  # rigid stiffness k3, kN/mm
FMAX_KN = 4994.0  # buckling force of the four-stage law, kN


def test_reference_defaults_are_the_studys_values():
    law = laws.StagedCoupler()
    assert law.tube_force == FCT_KN * 1e3
    assert law.rigid_stiffness == K3_KN_PER_MM * 1e6
    assert law.buckling_force is None and law.buckling_start is None
    # x2 from the documented estimates: buffer 0.07 m up to 1000 kN, solid buffer at
    # 100 kN/mm up to 1500 kN (5 mm), tube stroke 0.4 m.
    assert law.max_stroke == pytest.approx(0.07 + 0.005 + 0.4, abs=1e-12)
    assert law.tube_start == pytest.approx(0.075, abs=1e-12)


def test_four_stage_plateau_starts_83_96_mm_past_x2():
    law = laws.StagedCoupler(buckling_force=FMAX_KN * 1e3)
    plateau_mm = (FMAX_KN - FCT_KN) / K3_KN_PER_MM  # 83.96 mm
    assert law.buckling_start - law.max_stroke == pytest.approx(plateau_mm * 1e-3, abs=1e-5)
    assert law.buckling_start - law.max_stroke == pytest.approx(0.08396, abs=1e-5)
    x3 = law.max_stroke + plateau_mm * 1e-3
    beyond = x3 + np.array([0.0, 1e-4, 0.01, 0.1, 0.5, 2.0, 10.0])
    np.testing.assert_allclose(law.envelope(beyond), FMAX_KN * 1e3, rtol=1e-9)
    # Just before x3 the force is still on the rigid stage, below the plateau.
    before = law.envelope([x3 - 0.01])[0]
    assert before == pytest.approx((FMAX_KN - K3_KN_PER_MM * 10.0) * 1e3, abs=1.0)


def test_three_stage_force_200_mm_past_x2():
    law = laws.StagedCoupler()
    f = law.envelope([law.max_stroke + 0.200])[0]
    assert abs(f - (FCT_KN + K3_KN_PER_MM * 200.0) * 1e3) <= 1.0  # 9822.8 kN
    # and on the tube plateau the force is Fct
    mid = 0.5 * (law.tube_start + law.max_stroke)
    assert law.envelope([mid])[0] == pytest.approx(FCT_KN * 1e3, rel=1e-12)


# --------------------------------------------------------------------------------------
# 2. staged envelopes over the whole parameter space
# --------------------------------------------------------------------------------------


def staged_reference_envelope(kw: dict, d: np.ndarray) -> np.ndarray:
    """The documented compression envelope, written out independently."""
    x1, f1, ku = kw["buffer_stroke"], kw["buffer_force"], kw["unloading_stiffness"]
    fct, k3 = kw["tube_force"], kw["rigid_stiffness"]
    x_ts = x1 + (fct - f1) / ku
    x2 = x_ts + kw["tube_stroke"]
    f = np.where(
        d <= x1,
        f1 / x1 * d,
        np.where(d <= x_ts, f1 + ku * (d - x1), np.where(d <= x2, fct, fct + k3 * (d - x2))),
    )
    if kw["buckling_force"] is not None:
        f = np.minimum(f, kw["buckling_force"])
    return np.where(d < 0, kw["tension_stiffness"] * d, f)


def staged_grid(law: laws.StagedCoupler, extra: list[float]) -> np.ndarray:
    end = law.buckling_start if law.buckling_start is not None else law.max_stroke
    g = np.concatenate(
        [
            np.linspace(-0.2, 0.0, 21),
            np.linspace(0.0, end * 1.5 + 0.1, 301),
            np.array([law.buffer_stroke, law.tube_start, law.max_stroke, end + 5.0, end + 50.0]),
            np.asarray(extra, dtype=float),
        ]
    )
    return np.sort(g)


@given(staged_kwargs(buckling=True))
def test_staged_envelopes(kw):
    four = laws.StagedCoupler(**kw)
    three = laws.StagedCoupler(**{**kw, "buckling_force": None})
    fmax = kw["buckling_force"]
    x3 = four.buckling_start
    assert x3 is not None and x3 >= four.max_stroke
    d = staged_grid(four, [x3, x3 + 1e-6, x3 + 1.0])
    f4 = four.envelope(d)
    f3 = three.envelope(d)
    scale = max(fmax, float(np.max(np.abs(f3))))
    tol = REL * scale

    # non-decreasing, both laws
    assert np.all(np.diff(f4) >= -tol), d[np.argmin(np.diff(f4))]
    assert np.all(np.diff(f3) >= -tol), d[np.argmin(np.diff(f3))]
    # four-stage <= three-stage everywhere, equal wherever the three-stage is <= Fmax
    assert np.all(f4 <= f3 + tol)
    below = f3 <= fmax
    np.testing.assert_allclose(f4[below], f3[below], rtol=REL, atol=tol)
    # the plateau: exactly Fmax beyond x3
    past = d >= x3
    assert past.any()
    np.testing.assert_allclose(f4[past], fmax, rtol=REL)
    # x3 is where the three-stage law reaches Fmax: x2 + (Fmax - Fct)/k3
    assert x3 == pytest.approx(four.max_stroke + (fmax - kw["tube_force"]) / kw["rigid_stiffness"], rel=1e-12)
    # both match the documented closed form
    np.testing.assert_allclose(f4, staged_reference_envelope(kw, d), rtol=1e-9, atol=tol)
    np.testing.assert_allclose(f3, staged_reference_envelope({**kw, "buckling_force": None}, d), rtol=1e-9, atol=tol)


@given(staged_kwargs())
def test_staged_landmarks(kw):
    law = laws.StagedCoupler(**kw)
    x_ts = kw["buffer_stroke"] + (kw["tube_force"] - kw["buffer_force"]) / kw["unloading_stiffness"]
    assert law.tube_start == pytest.approx(x_ts, rel=1e-12)
    assert law.max_stroke == pytest.approx(x_ts + kw["tube_stroke"], rel=1e-12, abs=1e-15)
    assert law.max_stiffness >= kw["unloading_stiffness"]
    assert law.max_stiffness >= kw["tension_stiffness"]


# --------------------------------------------------------------------------------------
# 3. energy: no law returns more work than it took
# --------------------------------------------------------------------------------------


@st.composite
def law_and_cycle(draw, law_strategy):
    law = draw(law_strategy)
    lo, hi = law_range(law)
    return law, draw(closed_cycle(lo, hi))


@pytest.mark.parametrize(
    "name, strategy",
    [
        ("staged", staged_laws),
        ("crush", crush_laws()),
        ("elastic", piecewise_laws("elastic")),
        ("stiffness", piecewise_laws("stiffness")),
        ("quadratic", piecewise_laws("quadratic")),
        ("curve", piecewise_laws("curve")),
    ],
)
@given(data=st.data())
def test_closed_cycle_energy(name, strategy, data):
    law, path = data.draw(law_and_cycle(strategy))
    assert path[0] == 0.0 and path[-1] == 0.0 and len(path) <= 401
    r = law.response(path)
    assert r.force.shape == r.work.shape == r.stored.shape == r.dissipated.shape == path.shape
    assert_energy_sound(r, path, name)
    # the dissipation is by definition work minus the change in stored energy
    fscale = max(float(np.max(np.abs(r.force))), 1.0)
    tol = 1e-9 * fscale * max(float(np.max(np.abs(path))), 1e-9)
    np.testing.assert_allclose(r.dissipated, r.work - (r.stored - r.stored[0]), atol=tol, rtol=0)


WELL_BEHAVED = [
    ("staged", staged_kwargs(tension_failure=False).map(lambda kw: laws.StagedCoupler(**kw))),
    ("crush", crush_laws()),
    ("elastic", piecewise_laws("elastic")),
    ("stiffness", piecewise_laws("stiffness")),
    ("quadratic", piecewise_laws("quadratic")),
    ("curve", piecewise_laws("curve")),
    ("bump_stop", bump_stops),
    ("spring_damper", springs),
]


@pytest.mark.parametrize("name, strategy", WELL_BEHAVED)
@given(data=st.data())
def test_max_stiffness_bounds_every_tangent(name, strategy, data):
    """``max_stiffness`` is documented as the steepest tangent the law can present (it sets
    the stable time step): along any history the force moves no faster than that."""
    law, path = data.draw(law_and_cycle(strategy))
    r = law.response(path)
    k = law.max_stiffness
    h = np.diff(path)
    df = np.diff(r.force)
    eps = 1e-9 * max(float(np.max(np.abs(r.force))), 1.0)
    excess = np.abs(df) - k * np.abs(h) * (1 + 1e-9) - eps
    i = int(np.argmax(excess))
    assert excess[i] <= 0, (
        f"{name}: tangent {abs(df[i] / h[i])} N/m above max_stiffness {k} N/m at step {i + 1} "
        f"(d {path[i]} -> {path[i + 1]}, F {r.force[i]} -> {r.force[i + 1]})"
    )


@pytest.mark.parametrize("name, strategy", [w for w in WELL_BEHAVED if w[0] != "quadratic"])
@given(data=st.data())
def test_work_is_the_integral_of_the_force(name, strategy, data):
    """Each step's work is the integral of the force the law reports. The force of these
    laws is piecewise linear in the deflection; over a step of length h on which it is
    K-Lipschitz (K: the steeper of max_stiffness and the steepest chord seen), the integral
    differs from the trapezoid of the end forces by at most (K²h² - ΔF²)/(4K). (The
    quadratic rule's parabola is checked against its closed form below.)"""
    law, path = data.draw(law_and_cycle(strategy))
    r = law.response(path)
    h = np.diff(path)
    df = np.diff(r.force)
    dw = np.diff(r.work)
    fscale = max(float(np.max(np.abs(r.force))), 1.0)
    dscale = max(float(np.max(np.abs(path))), 1e-9)
    eps = 1e-9 * fscale
    # (K from the steps themselves, so that this test does not depend on max_stiffness)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = max(law.max_stiffness, float(np.nanmax(np.where(h != 0, np.abs(df / h), 0.0))))
    chord = 0.5 * (r.force[:-1] + r.force[1:]) * h
    bound = np.maximum(k * k * h * h - df * df, 0.0) / (4 * k) if k > 0 else np.zeros_like(h)
    err = np.abs(dw - chord) - bound
    i = int(np.argmax(err))
    assert err[i] <= eps * abs(h[i]) + 1e-9 * fscale * dscale / len(h), (
        f"{name}: step {i + 1} (d {path[i]} -> {path[i + 1]}, F {r.force[i]} -> {r.force[i + 1]}): "
        f"work {dw[i]} J, trapezoid {chord[i]} J, allowed deviation {bound[i]} J"
    )


def test_crush_damping_work_is_counted():
    """Crush damping (documented: viscous, acting while the element is in contact and not
    crushing) adds c·v to the force below the envelope; the damper's work c·v·Δd must then
    appear in the work and the dissipation, as it does for SpringDamper."""
    c, v, dt = 1.0e5, -0.1, 1.0e-4
    law = laws.Crush(plateau_force=1.0e6, stroke=0.3, initial_stiffness=5.0e8, damping=c)
    up = np.linspace(0.0, 0.01, 11)  # onto the plateau: crushing, no damping
    down = 0.01 + v * dt * np.arange(1, 51)  # elastic unloading at 0.1 m/s for 0.5 mm
    path = np.concatenate([up, down])
    rates = np.concatenate([np.zeros(up.size), np.full(down.size, v)])
    damped = law.response(path, rates)
    plain = law.response(path)
    # force: the rate-independent force plus c·v while unloading elastically (it stays > 0)
    np.testing.assert_allclose(damped.force[: up.size], plain.force[: up.size], rtol=1e-12)
    np.testing.assert_allclose(damped.force[up.size :], plain.force[up.size :] + c * v, rtol=1e-9)
    # energy: 50 steps of c·v·(v·dt) = 5 J more dissipated, and work = integral of the force
    viscous = c * v * v * dt * down.size
    assert damped.dissipated[-1] - plain.dissipated[-1] == pytest.approx(viscous, rel=1e-6)
    assert damped.work[-1] - plain.work[-1] == pytest.approx(viscous, rel=1e-6)


@given(piecewise_laws("elastic"), st.data())
def test_elastic_unloading_dissipates_nothing(law, data):
    lo, hi = law_range(law)
    path = data.draw(closed_cycle(lo, hi))
    r = law.response(path)
    fscale = max(float(np.max(np.abs(r.force))), 1.0)
    tol = 1e-9 * fscale * max(float(np.max(np.abs(path))), 1e-9)
    assert np.all(np.abs(r.dissipated) <= tol)
    # and the force is the loading curve, extrapolated linearly past both ends
    xs, ys = zip(*law.points)
    xs, ys = np.array(xs), np.array(ys)

    def ref(d):
        i = np.clip(np.searchsorted(xs, d, side="left") - 1, 0, len(xs) - 2)
        return ys[i] + (ys[i + 1] - ys[i]) * (d - xs[i]) / (xs[i + 1] - xs[i])

    np.testing.assert_allclose(r.force, ref(path), rtol=1e-9, atol=1e-9 * fscale)


@given(
    st.one_of(
        staged_laws, crush_laws(), piecewise_laws("elastic"), piecewise_laws("stiffness"), piecewise_laws("curve")
    ),
    st.data(),
)
def test_response_force_never_above_envelope(law, data):
    # (quadratic unloading is left out: its parabola may lie above a convex loading curve)
    lo, hi = law_range(law)
    path = data.draw(closed_cycle(max(lo, 0.0), max(hi, 0.1)))
    r = law.response(path)
    env = law.envelope(path)
    scale = max(float(np.max(np.abs(env))), 1.0)
    assert np.all(r.force <= env + 1e-9 * scale)
    if not isinstance(law, laws.StagedCoupler) and not isinstance(
        getattr(law, "unloading", None), laws.ElasticUnloading
    ):
        # compression-only elements: no tension, ever
        assert np.all(r.force >= -1e-9 * scale)


# --------------------------------------------------------------------------------------
# 4. unloading reaches zero force at a plastic set in [0, dmax]
# --------------------------------------------------------------------------------------


def load_unload(law, dmax: float, n_load: int = 150, n_unload: int = 250):
    up = np.linspace(0.0, dmax, n_load)
    down = np.linspace(dmax, -0.05, n_unload)[1:]
    path = np.concatenate([up, down])
    r = law.response(path)
    f_down = r.force[n_load:]
    step = (dmax + 0.05) / (n_unload - 1)
    return up, down, r, f_down, step


def first_zero(down: np.ndarray, f_down: np.ndarray) -> float:
    hit = np.nonzero(f_down <= 0.0)[0]
    assert hit.size, "the force never reached zero on unloading down to -0.05 m"
    return float(down[hit[0]])


@given(staged_kwargs(tension_failure=False), st.floats(0.01, 1.0))
def test_staged_unloading_reaches_zero_at_plastic_set(kw, frac):
    law = laws.StagedCoupler(**kw)
    end = law.buckling_start if law.buckling_start is not None else law.max_stroke
    dmax = frac * (end * 1.3 + 0.05)
    up, down, r, f_down, step = load_unload(law, dmax)
    z = first_zero(down, f_down)
    tiny = step + 1e-12
    assert -tiny <= z <= dmax
    # the unloading force never rises while the deflection falls
    fscale = max(float(np.max(np.abs(r.force))), 1.0)
    before = np.concatenate([[r.force[len(up) - 1]], f_down])
    assert np.all(np.diff(before) <= 1e-9 * fscale)
    if kw["buffer_hysteresis"] < 1.0:
        # The buffer's unloading branch only reaches zero at the set, and the set is what
        # is left once the buffer (x1) and the coupler body ((F - F1)/ku) spring back.
        fd = staged_reference_envelope(kw, np.array([dmax]))[0]
        x1, f1, ku = kw["buffer_stroke"], kw["buffer_force"], kw["unloading_stiffness"]
        s = max(0.0, dmax - x1 - (fd - f1) / ku) if dmax > law.tube_start else 0.0
        assert s - step - 1e-9 * max(dmax, 1e-3) <= z <= s + 1e-9 * max(dmax, 1e-3)


def crush_reference_envelope(law: laws.Crush, d: np.ndarray) -> np.ndarray:
    fp = law.plateau_force
    fpk = law.peak_force if law.peak_force is not None else fp
    d_peak = fpk / law.initial_stiffness
    ps = d_peak + law.peak_width
    d = np.maximum(np.asarray(d, dtype=float), 0.0)
    rise = law.initial_stiffness * d
    if law.peak_width > 0:
        drop = fpk + (fp - fpk) * (d - d_peak) / law.peak_width
    else:
        drop = np.full_like(d, fp)
    plateau = np.full_like(d, fp)
    dens = fp + law.densification_stiffness * (d - law.stroke)
    if law.peak_width > 0:
        return np.where(d <= d_peak, rise, np.where(d <= ps, drop, np.where(d <= law.stroke, plateau, dens)))
    # no peak width: straight from the peak to (stroke, plateau)
    line = fpk + (fp - fpk) * (d - d_peak) / (law.stroke - d_peak)
    return np.where(d <= d_peak, rise, np.where(d <= law.stroke, line, dens))


def crush_steepest(law: laws.Crush) -> float:
    fp = law.plateau_force
    fpk = law.peak_force if law.peak_force is not None else fp
    d_peak = fpk / law.initial_stiffness
    drop = abs(fp - fpk) / (law.peak_width if law.peak_width > 0 else law.stroke - d_peak)
    return max(law.initial_stiffness, drop, law.densification_stiffness)


@given(crush_laws())
def test_crush_envelope_closed_form(law):
    d = np.sort(np.concatenate([np.linspace(-0.1, law.stroke * 1.5, 400), [law.stroke]]))
    ref = crush_reference_envelope(law, d)
    scale = max(float(np.max(np.abs(ref))), 1.0)
    np.testing.assert_allclose(law.envelope(d), ref, rtol=1e-9, atol=1e-9 * scale)
    assert np.all(law.envelope(np.array([-1.0, -0.01])) == 0.0)  # no tension


@given(crush_laws(), st.floats(0.001, 1.3))
def test_crush_unloading_reaches_zero_at_plastic_set(law, frac):
    dmax = frac * law.stroke
    up, down, r, f_down, step = load_unload(law, dmax)
    z = first_zero(down, f_down)
    assert -step - 1e-12 <= z <= dmax
    ku = law.unloading_stiffness if law.unloading_stiffness is not None else crush_steepest(law)
    # The set after a monotonic load to dmax: unload from the envelope with ku.
    fd = crush_reference_envelope(law, np.array([dmax]))[0]
    s = dmax - fd / ku
    assert s >= -1e-12 * law.stroke
    eps = 1e-9 * law.stroke
    assert s - step - eps <= z <= s + eps
    # and nothing below the set: no tension
    assert np.all(f_down >= 0.0)


# --------------------------------------------------------------------------------------
# 5. fit_staged recovers a synthetic four-stage curve
# --------------------------------------------------------------------------------------


FIT_TRUTHS = [
    dict(buckling_force=4.994e6),  # the study's four-stage law
    dict(buckling_force=3.0e6, tube_force=1.2e6, rigid_stiffness=3.0e7, tube_stroke=0.3),
    dict(buckling_force=6.0e6, tube_force=2.0e6, rigid_stiffness=6.0e7, tube_stroke=0.5, unloading_stiffness=2e8),
]


@pytest.mark.parametrize("truth_kw", FIT_TRUTHS)
def test_fit_staged_recovers_noisy_four_stage_curve(truth_kw):
    truth = laws.StagedCoupler(**truth_kw)
    x3 = truth.buckling_start
    x = np.arange(0.0, x3 + 0.002, 0.0005)  # 0.5 mm spacing, up to 2 mm past x3
    f_true = truth.envelope(x)
    fmax_fits = []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        f = f_true * (1.0 + 0.005 * rng.standard_normal(x.size))
        fit = laws.fit_staged(x, f, max_stroke=truth.max_stroke, base=truth)
        assert isinstance(fit, laws.StagedCoupler)
        assert fit.tube_force == pytest.approx(truth.tube_force, rel=0.01), seed
        assert fit.rigid_stiffness == pytest.approx(truth.rigid_stiffness, rel=0.01), seed
        assert fit.max_stroke == pytest.approx(truth.max_stroke, rel=1e-9)
        # Fmax is, by the method, the largest sample: with 0.5 % noise it is biased up by
        # about 1-2 sigma and a single fit lands above +1 % for roughly one seed in ten.
        # Every fit stays within [-1 %, +2.5 % (5 sigma)]; the median within 1 %.
        assert truth.buckling_force * 0.99 <= fit.buckling_force <= truth.buckling_force * 1.025, seed
        fmax_fits.append(fit.buckling_force)
        # buffer, unloading and tension parameters come from base
        for name in ("buffer_stroke", "buffer_force", "buffer_hysteresis", "unloading_stiffness", "tension_stiffness"):
            assert getattr(fit, name) == getattr(truth, name)
    assert float(np.median(fmax_fits)) == pytest.approx(truth.buckling_force, rel=0.01)


def test_fit_staged_exact_curve_without_solid_buffer_stage():
    # (tube_force == buffer_force: the fitted mean must not round below buffer_force and
    # make fit_staged reject its own result)
    truth = laws.StagedCoupler(
        buffer_stroke=0.125,
        buffer_force=2.0e5,
        tube_force=2.0e5,
        tube_stroke=0.135,
        rigid_stiffness=5.0e6,
        buckling_force=4.0e5,
        unloading_stiffness=1.0e7,
    )
    x2, x3 = truth.max_stroke, truth.buckling_start
    x = np.unique(
        np.concatenate(
            [np.linspace(0.0, x2, 301)[:-1], np.linspace(x2, x3, 601), x3 + (x3 - x2) * np.array([0.005, 0.01])]
        )
    )
    fit = laws.fit_staged(x, truth.envelope(x), max_stroke=x2, base=truth)
    assert fit.tube_force == pytest.approx(truth.tube_force, rel=1e-6)
    assert fit.buckling_force == pytest.approx(truth.buckling_force, rel=1e-3)


@st.composite
def fit_truths(draw) -> laws.StagedCoupler:
    x1 = draw(fl(0.02, 0.15))
    f1 = draw(fl(2e5, 2e6))
    fct = f1 * draw(st.one_of(st.just(1.0), fl(1.0, 3.0)))
    k3 = draw(fl(5e6, 2e8))
    ku = max(k3, f1 / x1) * draw(fl(1.5, 10.0))
    x_ts = x1 + (fct - f1) / ku
    lt = x_ts * draw(fl(1.0, 5.0)) + 0.01  # the tube is on its plateau over [x2/2, x2]
    fmax = fct * draw(fl(2.0, 4.0))
    return laws.StagedCoupler(
        buffer_stroke=x1,
        buffer_force=f1,
        tube_force=fct,
        tube_stroke=lt,
        rigid_stiffness=k3,
        unloading_stiffness=ku,
        buckling_force=fmax,
    )


@given(fit_truths(), st.integers(0, 2**32 - 1))
def test_fit_staged_recovers_any_four_stage_curve(truth, seed):
    x2, x3 = truth.max_stroke, truth.buckling_start
    # dense: 300 points up to x2, 600 on the rigid stage, a few past x3
    x = np.unique(
        np.concatenate(
            [np.linspace(0.0, x2, 301)[:-1], np.linspace(x2, x3, 601), x3 + (x3 - x2) * np.array([0.005, 0.01])]
        )
    )
    f_true = truth.envelope(x)
    # without noise: the third-stage method is exact up to the sampling
    fit = laws.fit_staged(x, f_true, max_stroke=x2, base=truth)
    assert fit.tube_force == pytest.approx(truth.tube_force, rel=1e-6)
    assert fit.rigid_stiffness == pytest.approx(truth.rigid_stiffness, rel=1e-3)
    assert fit.buckling_force == pytest.approx(truth.buckling_force, rel=1e-3)
    # With 0.5 % noise the averaged quantities (tube force: a mean over [x2/2, x2]; k3: a
    # least-squares slope over 600 points) stay within 1 % by a wide statistical margin
    # (> 7 sigma). Fmax is a maximum of noisy samples, biased up by about 2 sigma = 1 %, so it
    # is checked with noise only in the fixed-seed test above.
    # (a tube force within the noise of the buffer force may fit below it, and a staged law
    # with tube_force < buffer_force does not exist: fit_staged then rightly refuses)
    if truth.tube_force < 1.01 * truth.buffer_force:
        return
    rng = np.random.default_rng(seed)
    noisy = f_true * (1.0 + 0.005 * rng.standard_normal(x.size))
    fit = laws.fit_staged(x, noisy, max_stroke=x2, base=truth)
    assert fit.tube_force == pytest.approx(truth.tube_force, rel=0.01)
    assert fit.rigid_stiffness == pytest.approx(truth.rigid_stiffness, rel=0.01)
    assert fit.buckling_force >= truth.buckling_force * 0.99


# --------------------------------------------------------------------------------------
# 6. hinge and friction
# --------------------------------------------------------------------------------------


axial_forces = st.one_of(st.just(0.0), fl(1.0, 5e6))


@given(hinges(), axial_forces, fl(0.05, 0.999), st.data())
def test_hinge_friction_saturates_below_the_limit(h0, n, frac, data):
    a = frac * h0.limit_angle
    slip = h0.friction_arm * n
    # a stick stiffness that has certainly slipped by angle a
    fs = max(h0.friction_stiffness, 2.0 * slip / a) * data.draw(fl(1.0, 10.0))
    h = h0.replace(friction_stiffness=fs)
    m = h.envelope(np.array([a, -a]), axial_force=n)
    expected = spring_moment(h, a) + h.friction_arm * n
    scale = max(abs(expected), 1.0)
    assert m[0] == pytest.approx(expected, rel=1e-9, abs=1e-9 * scale)
    assert m[1] == pytest.approx(-expected, rel=1e-9, abs=1e-9 * scale)
    # tension carries no friction
    mt = h.envelope(np.array([a]), axial_force=-n)
    assert mt[0] == pytest.approx(spring_moment(h, a), rel=1e-9, abs=1e-9)
    # before slip the friction element is elastic: at a small angle the moment is fs·a
    small = 0.5 * slip / fs
    if small > 0:
        ms = h.envelope(np.array([small]), axial_force=n)[0]
        assert ms == pytest.approx(spring_moment(h, small) + fs * small, rel=1e-9)


@given(hinges(), axial_forces, fl(1.0, 3.0))
def test_hinge_stop_beyond_limit(h, n, over):
    a = over * h.limit_angle
    m = h.envelope(np.array([a, -a]), axial_force=n)
    mf = min(h.friction_stiffness * a, h.friction_arm * n)
    expected = spring_moment(h, a) + mf + h.stop_stiffness * (a - h.limit_angle)
    scale = max(abs(expected), 1.0)
    assert m[0] == pytest.approx(expected, rel=1e-9, abs=1e-9 * scale)
    assert m[1] == pytest.approx(-expected, rel=1e-9, abs=1e-9 * scale)


@given(hinges(), st.data())
def test_hinge_cycle_dissipation(h, data):
    lim = h.limit_angle
    path = data.draw(closed_cycle(-1.5 * lim, 1.5 * lim))
    seed = data.draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    kind = data.draw(st.sampled_from(["constant", "random", "steps"]))
    if kind == "constant":
        axial = np.full(path.shape, data.draw(fl(0.0, 5e6)))
    elif kind == "random":
        axial = rng.uniform(-1e6, 5e6, path.shape)
    else:
        axial = np.repeat(rng.uniform(-1e6, 5e6, 8), -(-path.size // 8))[: path.size]
    r = h.response(path, axial)
    assert r.force.shape == path.shape
    fscale = max(float(np.max(np.abs(r.force))), 1.0)
    tol = 1e-9 * fscale * max(float(np.max(np.abs(path))), 1e-9)
    assert r.dissipated.min() >= -tol
    assert np.all(np.diff(r.dissipated) >= -tol)
    assert r.work[-1] >= r.stored[-1] - tol
    # the moment is bounded by the elastic parts plus the slip moment
    over = np.maximum(np.abs(path) - lim, 0.0)
    bound = np.abs(spring_moment(h, path)) + h.friction_arm * np.maximum(axial, 0.0) + h.stop_stiffness * over
    assert np.all(np.abs(r.force) <= bound * (1 + 1e-9) + 1e-9 * fscale)


@given(frictions, fl(-1e6, 1e7), st.lists(fl(-10.0, 10.0), min_size=1, max_size=50))
def test_friction_force_odd_and_bounded(fr, n, vs):
    v = np.array(vs)
    f = fr.force(v, n)
    fneg = fr.force(-v, n)
    np.testing.assert_allclose(fneg, -f, rtol=1e-15, atol=0)
    bound = fr.coefficient * max(n, 0.0)
    assert np.all(np.abs(f) <= bound * (1 + 1e-15))
    # against the motion: the same sign as the sliding velocity
    assert np.all(f * v >= 0)
    # the documented law F = μ N tanh(v / v_slip)
    np.testing.assert_allclose(f, bound * np.tanh(v / fr.slip_velocity), rtol=1e-12, atol=1e-12 * max(bound, 1.0))
    # large speeds reach the Coulomb force
    fl_ = fr.force(np.array([1e3 * fr.slip_velocity]), n)[0]
    assert fl_ == pytest.approx(bound, rel=1e-12, abs=1e-300)


@given(frictions, st.data())
def test_friction_response_dissipates_its_work(fr, data):
    path = data.draw(closed_cycle(-0.5, 0.5))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    t = np.cumsum(np.concatenate([[0.0], rng.uniform(1e-4, 0.1, path.size - 1)]))
    normal = rng.uniform(-1e5, 1e6, path.size)
    r = fr.response(path, t, normal)
    scale = max(fr.coefficient * 1e6 * 1.0, 1.0)
    np.testing.assert_allclose(r.dissipated, r.work, rtol=0, atol=1e-12 * scale)
    assert np.all(r.stored == 0.0)
    assert np.all(np.diff(r.dissipated) >= -1e-12 * scale)
    assert r.dissipated[0] == 0.0
    # each increment's force acts at its mean velocity, under that point's normal force
    v = np.diff(path) / np.diff(t)
    f_ref = fr.coefficient * np.maximum(normal[1:], 0.0) * np.tanh(v / fr.slip_velocity)
    np.testing.assert_allclose(r.force[1:], f_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(r.work[1:], np.cumsum(f_ref * np.diff(path)), rtol=1e-9, atol=1e-9 * scale)


# --------------------------------------------------------------------------------------
# 7. spring-damper and bump stop
# --------------------------------------------------------------------------------------


@given(springs, st.lists(fl(-1.0, 1.0), min_size=1, max_size=50))
def test_spring_damper_envelope(law, ds):
    d = np.array(ds)
    np.testing.assert_allclose(law.envelope(d), law.stiffness * d, rtol=1e-15, atol=0)


def bump_reference(law: laws.BumpStop, d: np.ndarray) -> np.ndarray:
    u = np.abs(d) - law.gap
    k, r = law.stiffness, law.ramp
    with np.errstate(all="ignore"):
        on_ramp = k * u * u / (2 * r) if r > 0 else np.zeros_like(u)
    f = np.where(u <= 0, 0.0, np.where(u < r, on_ramp, k * (u - r / 2)))
    return np.sign(d) * f


@given(bump_stops, st.lists(fl(-0.5, 0.5), min_size=1, max_size=50))
def test_bump_stop_envelope(law, ds):
    d = np.concatenate([np.array(ds), [law.gap, law.gap + law.ramp, -(law.gap + law.ramp), 0.0]])
    f = law.envelope(d)
    ref = bump_reference(law, d)
    scale = law.stiffness * (np.max(np.abs(d)) + 1e-12)
    np.testing.assert_allclose(f, ref, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(law.envelope(-d), -f, rtol=0, atol=0)
    inside = np.abs(d) <= law.gap
    assert np.all(f[inside] == 0.0)


@pytest.mark.parametrize("strategy", [springs, bump_stops], ids=["spring_damper", "bump_stop"])
@given(data=st.data())
def test_elastic_cycles_dissipate_nothing(strategy, data):
    law = data.draw(strategy)
    lo, hi = law_range(law)
    path = data.draw(closed_cycle(lo, hi))
    r = law.response(path)  # rates=None: no viscous force
    fscale = max(float(np.max(np.abs(r.force))), 1.0)
    scale = fscale * max(float(np.max(np.abs(path))), 1e-9)
    assert np.all(np.abs(r.dissipated) <= 1e-6 * scale)
    assert abs(r.work[-1]) <= 1e-6 * scale  # a closed elastic cycle gives everything back
    np.testing.assert_allclose(r.force, law.envelope(path), rtol=1e-12, atol=1e-12 * fscale)


@given(springs, st.data())
def test_spring_damper_viscous_dissipation(law, data):
    path = data.draw(closed_cycle(-0.2, 0.2))
    dt = 1e-3
    rates = np.gradient(path, dt)
    r = law.response(path, rates)
    np.testing.assert_allclose(r.force, law.stiffness * path + law.damping * rates, rtol=1e-12, atol=1e-6)
    # the viscous work of each increment is c·v·Δd at the increment's end rate
    expected = np.concatenate([[0.0], np.cumsum(law.damping * rates[1:] * np.diff(path))])
    scale = max(law.stiffness * 0.04 + law.damping * float(np.max(np.abs(rates))) * 0.2, 1.0)
    np.testing.assert_allclose(r.dissipated, expected, rtol=1e-9, atol=1e-9 * scale)


# --------------------------------------------------------------------------------------
# 8. frozen, picklable, round-trip through model_dump
# --------------------------------------------------------------------------------------

all_laws = st.one_of(axial_laws, hinges(), frictions)


@given(all_laws)
def test_laws_are_frozen(law):
    name = next(iter(type(law).model_fields))
    with pytest.raises(ValidationError):
        setattr(law, name, getattr(law, name))
    if hasattr(law, "stiffness"):
        with pytest.raises(ValidationError):
            law.stiffness = 1.0


@given(all_laws)
def test_laws_pickle_round_trip(law):
    back = pickle.loads(pickle.dumps(law))
    assert back == law
    assert type(back) is type(law)
    if isinstance(law, laws.StagedCoupler):
        assert back.max_stroke == law.max_stroke and back.buckling_start == law.buckling_start
    if not isinstance(law, laws.Friction):
        d = np.linspace(-0.1, 0.5, 17)
        np.testing.assert_array_equal(back.envelope(d), law.envelope(d))


@given(all_laws)
def test_laws_model_dump_round_trip(law):
    dump = law.model_dump()
    assert dump["kind"] == law.kind
    again = type(law)(**dump)
    assert again == law
    assert again.model_dump() == dump
    if hasattr(law, "max_stiffness") and not isinstance(law, laws.Hinge):
        assert again.max_stiffness == law.max_stiffness


def test_changed_copy_is_revalidated():
    law = laws.StagedCoupler()
    four = law.replace(buckling_force=4.994e6)
    assert four.buckling_start is not None and law.buckling_start is None
    assert four.buckling_start - four.max_stroke == pytest.approx((4994 - 1500) / 41.614 * 1e-3, abs=1e-8)
    assert math.isclose(law.tube_force, 1.5e6)


def test_quadratic_unloading_stays_finite_at_subnormal_deflections():
    """A parabola only 1e-315 m wide under 1e-309 N: its energy F·(x − s)³/(3·w²) must not
    underflow w² to zero (it returned NaN)."""
    tiny = 2.225073858507203e-309
    law = laws.PiecewiseLinear(
        points=[(0.0, 0.0), (0.125, tiny), (0.25, tiny)], unloading=laws.QuadraticUnloading(offset=0.0)
    )
    path = np.array([0.0, *(1.67298786e-315 * np.arange(1, 30)), 0.0])
    r = law.response(path)
    for what in ("force", "work", "stored", "dissipated"):
        assert np.all(np.isfinite(getattr(r, what))), what
    assert_energy_sound(r, path, "subnormal quadratic")


@pytest.mark.parametrize("offset", [0.0, 0.3])
def test_quadratic_set_does_not_depend_on_how_the_loading_is_stepped(offset):
    """A stiffening curve whose natural parabola would hold more than the loading work: the
    rule must book the largest shortfall max W(x) − (1 − offset)·F(x)·x/3 met on the way
    (here on the first, soft piece), however many steps reach the peak."""
    pts = [(0.0, 0.0), (0.2, 1e5), (0.3, 2e6)]
    law = laws.PiecewiseLinear(points=pts, unloading=laws.QuadraticUnloading(offset=offset))
    x = np.linspace(0.0, 0.3, 300001)
    f = np.interp(x, *zip(*pts))
    w = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(x))])
    booked = max(0.0, float(np.max(w - (1 - offset) * f * x / 3)))
    unloaded = []
    for n in (1, 2, 3, 10, 1000):
        r = law.response(np.concatenate([np.linspace(0.0, 0.3, n + 1), [0.25, 0.0]]))
        assert r.dissipated[-1] == pytest.approx(booked, rel=1e-6), n
        unloaded.append(r.force[-2])
    assert max(unloaded) - min(unloaded) <= 1e-9 * max(unloaded)


@pytest.mark.parametrize("n", [400, 2001])
def test_fit_staged_finds_the_peak_of_a_curve_that_ends_at_it(n):
    """A test stopped at the buckling load: the smoothing window must stay centred at the
    last point (a one-sided window fitted Fmax about 1 % low)."""
    truth = laws.StagedCoupler(buckling_force=4.994e6)
    x = np.linspace(0.0, truth.buckling_start, n)
    fit = laws.fit_staged(x, truth.envelope(x), max_stroke=truth.max_stroke, base=truth)
    assert fit.buckling_force == pytest.approx(truth.buckling_force, rel=1e-6)
    assert fit.rigid_stiffness == pytest.approx(truth.rigid_stiffness, rel=1e-6)


def test_curve_unloading_that_would_cross_the_loading_curve_past_its_points_is_refused():
    """Below the loading curve at every point, but rising faster past the last ones: it
    would cross above the loading curve (and hand back energy) beyond 0.6 m."""
    with pytest.raises(ScenarioError, match=r"unloading.points.*last slope"):
        laws.PiecewiseLinear(
            points=[(0.0, 0.0), (0.1, 1e6), (0.2, 1.1e6)],
            unloading=laws.CurveUnloading(points=[(0.05, 0.0), (0.2, 1e6)], stiffness=1e8),
        )


def test_a_crushed_device_pulled_clear_carries_nothing_until_pushed_past_its_set():
    # Crushed 0.1 m, pulled clear and pushed back to 0.05 m: its set is 0.1 m less the
    # elastic spring-back F/k, so it carries nothing there (it used to crush again).
    crush = laws.Crush(plateau_force=1.05e6, stroke=0.3)
    f = crush.response([0, 0.1, 0, 0.05]).force
    assert list(f) == [0.0, 1.05e6, 0.0, 0.0]
    end = laws.PiecewiseLinear(
        points=[(0, 0), (0.01, 1.5e6), (1, 1.5e6)], unloading=laws.StiffnessUnloading(stiffness=1e9)
    )
    f = end.response([0, 0.1, 0.09, 0.085, 0, 0.02, 0.05]).force
    # Set 0.1 − 1.5e6/1e9 = 0.0985 m: the elastic line carries 1.5e6 − 1e9·0.01 < 0 at 0.09.
    assert list(f[3:]) == [0.0, 0.0, 0.0, 0.0]


def test_an_unloading_curve_steeper_only_by_round_off_is_accepted():
    # An unloading curve made from the loading curve in floating point (scaled, shifted)
    # can come out steeper past its last point by a few parts in 1e7: that is round-off,
    # not a curve that would cross above the loading curve; one 1e-3 steeper is refused.
    pts = [(0.0, 0.0), (0.01, 3e6), (0.5, 3e6 + 0.00512 * 0.49)]

    def unloading(excess):
        upts = [(0.05, 0.0), (0.5, 1e6), (1.0, 1e6 + 0.00512 * (1 + excess) * 0.5)]
        return laws.CurveUnloading(points=upts, stiffness=1e9)

    laws.PiecewiseLinear(points=pts, unloading=unloading(3e-7))
    with pytest.raises(ScenarioError, match=r"unloading.points.*last slope"):
        laws.PiecewiseLinear(points=pts, unloading=unloading(1e-3))


def test_the_vertical_bump_stop_holds_a_falling_body_and_frees_a_lifting_one():
    # The car body comes down onto its vertical stop; lifting, it is free of it (the
    # stop used to pull a rising car end down as hard as it held a falling one).
    from railcrash.vehicle import Secondary

    stop = Secondary().vertical_stop
    assert stop.sides == "compression"
    both = stop.replace(sides="both")
    d = np.array([0.05, 0.08, 0.2])
    assert np.array_equal(stop.envelope(d), both.envelope(d))
    assert np.all(both.envelope(-d) < 0)
    assert np.all(stop.envelope(-d) == 0)


def test_a_hinge_written_with_centring_stiffness_reads_as_the_same_linear_joint():
    """Files from before the spring curve: centring_stiffness k is the spring [(0,0),(1,k)]
    and the friction it gave stays; both read give the same moments."""
    old = laws.Hinge.model_validate(
        {
            "kind": "hinge",
            "centring_stiffness": 5e4,
            "friction_arm": 0.01,
            "friction_stiffness": 1e7,
            "limit_angle": 0.1,
            "stop_stiffness": 1e8,
        }
    )
    assert old.spring == [(0.0, 0.0), (1.0, 5e4)] and old.friction_arm == 0.01
    a = np.linspace(-0.15, 0.15, 31)
    expected = 5e4 * a + np.clip(1e7 * a, -0.01 * 2e6, 0.01 * 2e6) + 1e8 * np.sign(a) * np.maximum(np.abs(a) - 0.1, 0)
    np.testing.assert_allclose(old.envelope(a, axial_force=2e6), expected, rtol=1e-12, atol=1e-6)
    with pytest.raises(ScenarioError, match="either spring or"):
        laws.Hinge(centring_stiffness=5e4, spring=[(0, 0), (1, 1)], limit_angle=0.1, stop_stiffness=0.0)


@given(hinges(), st.data())
def test_a_joint_springs_stored_energy_is_the_area_under_its_curve(h, data):
    """Without friction, the stored energy at angle a is ∫₀^|a| M da (midpoint rule on the
    curve's own definition), and no energy is dissipated going there and back."""
    h = h.replace(friction_arm=0.0, stop_stiffness=0.0)
    a = data.draw(fl(-0.8, 0.8))
    r = h.response(np.array([0.0, a, 0.0]))
    xs = (np.arange(4000) + 0.5) / 4000 * abs(a)
    area = float(np.sum(np.abs(spring_moment(h, xs))) * abs(a) / 4000)
    assert r.stored[1] == pytest.approx(area, rel=1e-4, abs=1e-9)
    assert abs(r.dissipated[-1]) <= 1e-9 * max(area, 1.0)


# --- A stiffness below a loading slope, and the contact damper (B1's coupler) -----------

B1_CURVE = [(0.0, 0.0), (0.06, 1.0e6), (0.061, 1.5e6), (0.56, 1.5e6), (0.644, 4.994e6), (1.644, 4.994e6)]
B1_KU = 1.0e8  # N/m, below the 1 mm ramp's 5e8 N/m


def _b1_spring(path, points=B1_CURVE, ku=B1_KU):
    """B1's rule, written from its spec (benches/b1/README.md), independently of the core:
    smax moves first; on the curve at a new largest deflection, else on the line
    max(0, E(smax) − ku·(smax − s))."""
    xs, ys = zip(*points)
    env = lambda s: float(np.interp(s, xs, ys)) if s >= 0 else 0.0
    smax, out = 0.0, []
    for s in path:
        smax = max(smax, s)
        out.append(env(s) if s >= smax else max(0.0, env(smax) - ku * (smax - s)))
    return np.array(out)


def test_a_stiffness_below_a_ramp_unloads_from_the_peak_as_b1_specifies():
    """Refused before (the line is softer than the 1 mm ramp): now the line from the
    largest deflection's force, which lies above the ramp while unloading on it."""
    law = laws.PiecewiseLinear(points=B1_CURVE, unloading=laws.StiffnessUnloading(stiffness=B1_KU))
    path = [0.0, 0.03, 0.0605, 0.0603, 0.0608, 0.061, 0.2, 0.19, 0.1, 0.2, 0.3, 0.0, -0.1, 0.25, 0.7, 0.69, 0.0]
    np.testing.assert_allclose(law.response(path).force, _b1_spring(path), rtol=1e-12, atol=1e-6)
    # Unloading on the ramp: the line (1450 kN half a millimetre down) is above the curve.
    assert law.response([0.061, 0.0605]).force[-1] == pytest.approx(1.45e6)
    assert law.envelope([0.0605])[0] == pytest.approx(1.25e6)
    # Its stable step counts the ramp, not the softer line.
    assert law.max_stiffness == pytest.approx(5e8)


@given(st.lists(fl(-0.05, 0.8), min_size=2, max_size=40))
def test_the_peak_rule_s_work_is_the_integral_of_its_force_and_creates_no_energy(path):
    """Work is exact (the trapezoid of the force over the path refined 2000× converges on
    it), stored energy is the line's triangle f²/2k, and dissipation never falls."""
    law = laws.PiecewiseLinear(points=B1_CURVE, unloading=laws.StiffnessUnloading(stiffness=B1_KU))
    n = 2000
    fine = np.concatenate([[0.0], *[np.linspace(a, b, n + 1)[1:] for a, b in zip([0.0, *path[:-1]], path)]])
    r, rf = law.response(path), law.response(fine)
    trapezoid = np.concatenate([[0.0], np.cumsum(0.5 * (rf.force[1:] + rf.force[:-1]) * np.diff(fine))])
    scale = 5e6 * float(np.sum(np.abs(np.diff([0.0, *path]))))  # the largest force times the path's length
    np.testing.assert_allclose(r.work, trapezoid[n::n], rtol=0, atol=1e-5 * scale + 1e-6)
    np.testing.assert_allclose(r.stored, r.force**2 / (2 * B1_KU), rtol=1e-12, atol=1e-9)
    assert np.all(np.diff(r.dissipated) >= -1e-6 * max(1.0, float(np.max(np.abs(r.work)))))


def test_the_contact_damper_acts_only_in_contact_and_never_pulls():
    """F = max(0, F_s + c·ḋ) while the spring carries force, else 0 (B1's coupler damper)."""
    c = 5.0e4
    law = laws.PiecewiseLinear(points=B1_CURVE, unloading=laws.StiffnessUnloading(stiffness=B1_KU), damping=c)
    path = [0.0, 0.05, 0.07, 0.069, 0.055, 0.05, 0.06]
    rates = [1.0, 2.0, 3.0, -0.5, -40.0, -1.0, 1.0]
    fs = _b1_spring(path)
    expected = np.where(fs > 0, np.maximum(0.0, fs + c * np.array(rates)), 0.0)
    np.testing.assert_allclose(law.response(path, rates).force, expected, rtol=1e-12, atol=1e-6)
    with pytest.raises(ScenarioError, match="damping"):
        laws.PiecewiseLinear(points=B1_CURVE, damping=-1.0)


def test_a_staged_coupler_with_no_tension_stiffness_is_compression_only():
    law = laws.StagedCoupler(tension_stiffness=0.0)
    r = law.response([0.0, -0.1, -0.3, 0.05, -0.2])
    assert list(r.force[[1, 2, 4]]) == [0.0, 0.0, 0.0] and r.force[3] > 0
    assert np.all(r.stored >= 0) and r.dissipated[-1] >= -1e-9


@pytest.mark.parametrize(
    "law",
    [
        laws.StagedCoupler(),
        laws.Crush(plateau_force=1e6, stroke=0.3),
        laws.Hinge.linear(1e6, 0.1, 1e7),
        laws.Friction(coefficient=0.3),
    ],
    ids=lambda law: type(law).__name__,
)
def test_a_law_owns_its_core_law_and_pickles_as_its_parameters(law, monkeypatch):
    """Built once, a law evaluates through the core law it owns: nothing is converted per
    call (its parameters are never dumped again), and it pickles and copies as its
    parameters, equal to itself."""
    import copy

    again = pickle.loads(pickle.dumps(law))
    assert again == law and copy.deepcopy(law) == law
    x = np.array([0.0, 0.05, 0.2])
    before = law.force(x, 1e3) if isinstance(law, laws.Friction) else law.envelope(x)

    def no_dump(*a, **k):
        raise AssertionError("a law was converted again to be evaluated")

    monkeypatch.setattr(type(law), "model_dump", no_dump)
    after = law.force(x, 1e3) if isinstance(law, laws.Friction) else law.envelope(x)
    assert np.array_equal(before, after)
