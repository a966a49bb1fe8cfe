"""Unit and axis conversions at the engine boundary, against hand-computed values."""

import math

import numpy as np
import pytest

from safeland.backends.conversions import (
    ned_to_world,
    ned_yaw_to_world_yaw,
    quaternion_wxyz_to_yaw,
    unreal_rotation_to_world_yaw,
    unreal_to_world_location,
    vector_to_ned,
    world_to_ned,
    world_to_unreal_location,
    world_yaw_to_ned_yaw,
    world_yaw_to_unreal_rotation,
    yaw_to_quaternion_wxyz,
)


def test_unreal_location_is_centimetres_with_y_flipped():
    np.testing.assert_allclose(world_to_unreal_location([1.0, 2.0, 3.0]), [100.0, -200.0, 300.0])
    np.testing.assert_allclose(
        unreal_to_world_location([[-50.0, 250.0, 60.0]]), [[-0.5, -2.5, 0.6]]
    )
    p = np.random.default_rng(0).uniform(-15, 15, (20, 3))
    np.testing.assert_allclose(unreal_to_world_location(world_to_unreal_location(p)), p, atol=1e-12)


@pytest.mark.parametrize(
    ("yaw_deg", "unreal_yaw"),
    [(0, -90.0), (90, 180.0), (180, 90.0), (270, 0.0), (-90, 0.0), (45, -135.0)],
)
def test_unreal_rotation_points_the_image_top_along_body_y(yaw_deg, unreal_yaw):
    pitch, yaw_u, roll = world_yaw_to_unreal_rotation(math.radians(yaw_deg))
    assert (pitch, roll) == (-90.0, 0.0)
    assert yaw_u == pytest.approx(unreal_yaw)
    # Unreal forward (cos, sin) in (x, y_unreal) is world (cos, -sin): must be body +y.
    fwd = np.array([math.cos(math.radians(yaw_u)), -math.sin(math.radians(yaw_u))])
    th = math.radians(yaw_deg)
    np.testing.assert_allclose(fwd, [-math.sin(th), math.cos(th)], atol=1e-12)
    assert unreal_rotation_to_world_yaw(yaw_u) == pytest.approx(
        math.radians(yaw_deg) % (2 * math.pi)
    )


def test_ned_is_north_east_down_from_an_origin():
    origin = (10.0, -5.0, 2.0)
    np.testing.assert_allclose(world_to_ned([1.0, 2.0, 3.0], origin), [12.0, -4.0, -1.0])
    np.testing.assert_allclose(ned_to_world([12.0, -4.0, -1.0], origin), [1.0, 2.0, 3.0])
    # A vector (a wind of 3 m/s east, 1 m/s north, 0.5 m/s up) takes no origin.
    np.testing.assert_allclose(vector_to_ned([3.0, 1.0, 0.5]), [1.0, 3.0, -0.5])
    np.testing.assert_allclose(vector_to_ned(vector_to_ned([3.0, 1.0, 0.5])), [3.0, 1.0, 0.5])


def test_ned_yaw_and_quaternion():
    # World yaw 90 deg (body +y = world -x = west): the nose points west, NED yaw -90 deg.
    assert world_yaw_to_ned_yaw(math.pi / 2) == pytest.approx(-math.pi / 2)
    assert ned_yaw_to_world_yaw(-math.pi / 2) == pytest.approx(math.pi / 2)
    w, x, y, z = yaw_to_quaternion_wxyz(math.pi / 2)
    assert (w, x, y, z) == pytest.approx((math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)))
    for psi in np.linspace(-3.1, 3.1, 13):
        assert quaternion_wxyz_to_yaw(*yaw_to_quaternion_wxyz(psi)) == pytest.approx(psi)
