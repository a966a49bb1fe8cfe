import math

import numpy as np
import pytest

from safeland.config import ConfigError, DynamicsConfig
from safeland.sim.dynamics import (
    first_order_displacement,
    first_order_response,
    integrate_period,
    limit_acceleration,
    velocity_setpoints,
)


def _fly(dyn, v_set, wind, periods, v0=None):
    """Velocities and positions after each of ``periods`` control periods."""
    n = v_set.shape[0]
    v = np.zeros((n, 3)) if v0 is None else v0.copy()
    rate, position = np.zeros(n), np.zeros((n, 3))
    vs, ps = [], []
    for _ in range(periods):
        d, v, rate, _ = integrate_period(v, rate, v_set, np.zeros(n), wind, dyn)
        position = position + d
        vs.append(v.copy())
        ps.append(position.copy())
    return np.array(vs), np.array(ps)


@pytest.mark.parametrize("drag", [0.0, 0.3])
def test_velocity_response_matches_the_first_order_solution(drag):
    """Set-points small enough that no acceleration limit binds: the integrated velocity and
    position equal the closed-form first-order solution (with drag and wind) to 1e-6."""
    dyn = DynamicsConfig(drag=drag)
    v_set = np.array([[0.3, -0.2, 0.1], [-0.1, 0.25, -0.3]])
    wind = np.array([[1.0, -0.5, 0.0], [0.0, 0.0, 0.2]])
    vs, ps = _fly(dyn, v_set, wind, 30)
    tau, k = dyn.time_constant, drag
    tau_eff = tau / (1 + tau * k)
    target = (v_set + tau * k * wind) / (1 + tau * k)
    for j in range(30):
        t = (j + 1) * dyn.period
        expected_v = target * (1 - math.exp(-t / tau_eff))
        expected_p = target * t - target * tau_eff * (1 - math.exp(-t / tau_eff))
        np.testing.assert_allclose(vs[j], expected_v, atol=1e-6, rtol=0)
        np.testing.assert_allclose(ps[j], expected_p, atol=1e-6, rtol=0)


def test_first_order_helpers_by_hand():
    assert first_order_response(0.0, 2.0, 0.5, 0.5) == pytest.approx(2.0 * (1 - math.exp(-1)))
    # integral of 2 (1 - e^(-t/0.5)) over [0, 0.5]: 1 - 2 * 0.5 * (1 - e^-1)
    assert first_order_displacement(0.0, 2.0, 0.5, 0.5) == pytest.approx(1.0 - (1 - math.exp(-1)))


def test_response_does_not_depend_on_the_substep_when_no_limit_binds():
    v_set = np.array([[0.2, 0.1, -0.2]])
    wind = np.array([[0.5, 0.0, 0.0]])
    a = _fly(DynamicsConfig(substeps=1), v_set, wind, 10)
    b = _fly(DynamicsConfig(substeps=50), v_set, wind, 10)
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)
    np.testing.assert_allclose(a[1], b[1], atol=1e-12)


def test_acceleration_limits_hold():
    """Full set-points from rest and reversals: no sub-step accelerates beyond the limits."""
    dyn = DynamicsConfig(control_rate=100.0, substeps=1, drag=0.0)  # 10 ms sub-steps
    rng = np.random.default_rng(0)
    n = 64
    v, rate = np.zeros((n, 3)), np.zeros(n)
    limited = 0
    for t in range(900):
        if t % 300 == 0:  # a new full set-point every 3 s
            v_set, _ = velocity_setpoints(rng.choice([-1.0, 1.0], (n, 4)), np.zeros(n), dyn)
        _, new_v, rate, _ = integrate_period(v, rate, v_set, np.zeros(n), np.zeros((n, 3)), dyn)
        accel = (new_v - v) / dyn.period
        horizontal = np.hypot(accel[:, 0], accel[:, 1])
        assert np.all(horizontal <= dyn.max_horizontal_acceleration + 1e-9)
        assert np.all(np.abs(accel[:, 2]) <= dyn.max_vertical_acceleration + 1e-9)
        limited += np.sum(horizontal > 0.99 * dyn.max_horizontal_acceleration)
        v = new_v
    assert limited > 0  # the limit did bind
    np.testing.assert_allclose(v, v_set, atol=1e-2)  # and the set-point is still reached


def test_limit_acceleration_scales_the_horizontal_norm_and_clips_vertical():
    accel = np.array([[6.0, 8.0, -9.0], [1.0, 1.0, 1.0]])
    out, limited = limit_acceleration(accel, 5.0, 4.0)
    np.testing.assert_allclose(out, [[3.0, 4.0, -4.0], [1.0, 1.0, 1.0]])
    assert limited.tolist() == [True, False]


def test_velocity_setpoints_are_body_frame_and_scaled():
    dyn = DynamicsConfig()
    actions = np.array([[1.0, 0.0, -1.0, 0.5], [0.0, 1.0, 0.5, -1.0]])
    v, rate = velocity_setpoints(actions, np.array([math.pi / 2, 0.0]), dyn)
    # image right at yaw 90 degrees is world +y
    np.testing.assert_allclose(v, [[0.0, 3.0, -2.0], [0.0, 3.0, 1.0]], atol=1e-12)
    np.testing.assert_allclose(rate, [math.radians(45.0), -math.radians(90.0)])


def test_yaw_rate_follows_its_first_order_lag():
    dyn = DynamicsConfig()
    r_set = np.array([1.0])
    _, _, rate, dyaw = integrate_period(
        np.zeros((1, 3)), np.zeros(1), np.zeros((1, 3)), r_set, np.zeros((1, 3)), dyn
    )
    tau, t = dyn.yaw_time_constant, dyn.period
    assert rate[0] == pytest.approx(1 - math.exp(-t / tau), abs=1e-12)
    assert dyaw[0] == pytest.approx(t - tau * (1 - math.exp(-t / tau)), abs=1e-12)


def test_zero_set_point_without_wind_holds_still():
    dyn = DynamicsConfig()
    vs, ps = _fly(dyn, np.zeros((3, 3)), np.zeros((3, 3)), 50)
    assert np.all(vs == 0.0) and np.all(ps == 0.0)


def test_wind_pushes_through_drag_only():
    wind = np.array([[2.0, 0.0, 0.0]])
    still = _fly(DynamicsConfig(drag=0.0), np.zeros((1, 3)), wind, 20)[1]
    pushed = _fly(DynamicsConfig(drag=0.3), np.zeros((1, 3)), wind, 20)[1]
    assert np.all(still == 0.0)
    assert pushed[-1, 0, 0] > 0.0 and pushed[-1, 0, 1] == 0.0 and pushed[-1, 0, 2] == 0.0


@pytest.mark.parametrize(
    "field, value",
    [("control_rate", 0.0), ("substeps", 0), ("time_constant", -1.0), ("drag", -0.1),
     ("max_horizontal_acceleration", 0.0), ("stationary_threshold", 1.0)],
)  # fmt: skip
def test_bad_dynamics_fields_name_themselves(field, value):
    with pytest.raises(ConfigError, match=f"DynamicsConfig.{field}"):
        DynamicsConfig(**{field: value})
