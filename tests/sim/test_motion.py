import math

import numpy as np
import pytest

from safeland.config import ConfigError, MotionConfig
from safeland.sim.motion import (
    DOWN_ACTION,
    LATTICE,
    STATIONARY_ACTION,
    action_index,
    apply_move,
    flight_area,
    geofence_position,
    lattice_delta,
    sample_reset_pose,
)


def test_lattice_is_the_27_vertices():
    assert LATTICE.shape == (27, 3)
    assert len({tuple(v) for v in LATTICE}) == 27
    assert set(LATTICE.ravel()) == {-1, 0, 1}
    assert tuple(LATTICE[STATIONARY_ACTION]) == (0, 0, 0) and STATIONARY_ACTION == 13
    assert tuple(LATTICE[DOWN_ACTION]) == (0, 0, -1) and DOWN_ACTION == 12
    for a in range(27):
        assert action_index(*LATTICE[a]) == a
    with pytest.raises(ValueError, match="dz must be one of -1, 0, 1"):
        action_index(0, 0, 2)


def test_body_frame_rotates_with_yaw_world_frame_does_not():
    right = action_index(1, 0, 0)
    up = action_index(0, 1, 1)
    yaw = np.array([0.0, math.pi / 2, math.pi])
    body = lattice_delta(np.array([right, right, up]), yaw, 0.2, "body")
    np.testing.assert_allclose(body, [[0.2, 0, 0], [0, 0.2, 0], [0, -0.2, 0.2]], atol=1e-12)
    world = lattice_delta(np.array([right, right, up]), yaw, 0.2, "world")
    np.testing.assert_allclose(world, [[0.2, 0, 0], [0.2, 0, 0], [0, 0.2, 0.2]], atol=1e-12)


def test_walls_and_ceiling_collide_and_stop():
    m = MotionConfig()
    pos = np.array([[14.9, 0, 10], [0, -14.95, 10], [0, 0, 24.9], [0, 0, 10], [0, 0, 0.1]])
    delta = np.array([[0.2, 0, 0], [0, -0.2, 0], [0, 0, 0.2], [0.2, 0.2, -0.2], [0, 0, -0.2]])
    new, collided = apply_move(pos, delta, m)
    np.testing.assert_array_equal(collided, [True, True, True, False, False])
    np.testing.assert_allclose(new[0], [15, 0, 10])
    np.testing.assert_allclose(new[2], [0, 0, 25])
    np.testing.assert_allclose(new[3], [0.2, 0.2, 9.8])
    assert new[4, 2] == 0.0  # the floor is not a wall


def test_a_stopping_move_ends_where_it_first_meets_a_wall():
    # wall_contact="stop": the whole move halts at the first wall or ceiling it meets, as
    # UnrealCV's moveto (a swept SetActorLocation) does; "slide" stops only the blocked axis.
    stop = MotionConfig(wall_contact="stop", collision_tolerance=0.1)
    slide = MotionConfig(collision_tolerance=0.1)
    assert MotionConfig().wall_contact == "slide"
    pos = np.array([[14.88, 0.0, 10.0], [0.0, 0.0, 24.88], [0.0, 0.0, 10.0]])
    delta = np.array([[0.2, 0.2, -0.2], [0.2, 0.0, 0.2], [0.2, 0.2, -0.2]])
    new, collided = apply_move(pos, delta, stop)
    # 60 % of the way the wall at x = 15 stops it: 0.4 x 0.35 m short of the target
    np.testing.assert_allclose(new, [[15.0, 0.12, 9.88], [0.12, 0.0, 25.0], [0.2, 0.2, 9.8]])
    assert collided.tolist() == [True, True, False]
    new, collided = apply_move(pos, delta, slide)
    np.testing.assert_allclose(new, [[15.0, 0.2, 9.8], [0.2, 0.0, 25.0], [0.2, 0.2, 9.8]])
    assert collided.tolist() == [False, False, False]  # 8 cm short of the target


def test_wall_contact_is_validated():
    with pytest.raises(ConfigError, match="MotionConfig.wall_contact"):
        MotionConfig(wall_contact="bounce")


def test_reset_pose_distribution():
    m = MotionConfig()
    rng = np.random.default_rng(0)
    poses = [sample_reset_pose(rng, m) for _ in range(2000)]
    p = np.array([q[0] for q in poses])
    yaw_deg = np.degrees([q[1] for q in poses])
    assert p[:, 0].min() >= -15 and p[:, 0].max() <= 15
    assert p[:, 2].min() >= 5 and p[:, 2].max() <= 25
    assert abs(p[:, 2].mean() - 15) < 0.5
    np.testing.assert_allclose(yaw_deg, np.round(yaw_deg), atol=1e-9)  # integer degrees
    assert yaw_deg.min() >= 0 and yaw_deg.max() < 360
    a = sample_reset_pose(np.random.default_rng(5), m)
    b = sample_reset_pose(np.random.default_rng(5), m)
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]


def test_each_mav_collides_with_its_own_walls():
    m = MotionConfig()
    walls = np.array([[-15, 15, -15, 15], [-20, 20, -20, 20], [-20, 20, -5, 5.0]])
    pos = np.array([[14.9, 0, 10], [14.9, 0, 10], [0, 4.9, 10]])
    delta = np.array([[0.2, 0, 0], [0.2, 0, 0], [0, 0.2, 0]])
    new, collided = apply_move(pos, delta, m, walls)
    np.testing.assert_array_equal(collided, [True, False, True])
    np.testing.assert_allclose(new[:, :2], [[15, 0], [15.1, 0], [0, 5]])
    new, collided = apply_move(np.array([[19.9, 0, 10.0]]), np.array([[0.2, 0, 0]]), m, walls[1])
    assert collided[0] and new[0, 0] == 20.0


def test_reset_area_is_the_flight_area():
    m = MotionConfig()
    np.testing.assert_array_equal(flight_area(m), [-15, 15, -15, 15])
    walls = flight_area(m, (10.0, 30.0, -2.0, 2.0))
    p = np.array([sample_reset_pose(np.random.default_rng(s), m, walls)[0] for s in range(300)])
    assert 10 <= p[:, 0].min() and p[:, 0].max() <= 30 and -2 <= p[:, 1].min() <= p[:, 1].max() <= 2
    # Walls equal to the motion config's draw the very same pose from one seed.
    a = sample_reset_pose(np.random.default_rng(3), m)
    b = sample_reset_pose(np.random.default_rng(3), m, flight_area(m))
    np.testing.assert_array_equal(a[0], b[0])


def test_geofence_position_at_known_poses():
    walls = np.array([[-15, 15, -15, 15], [-20, 20, 0, 10], [-20, 20, 0, 10.0]])
    pos = np.array([[15, -15, 3], [10, 5, 3], [-20, 2.5, 3.0]])
    np.testing.assert_allclose(geofence_position(pos, walls), [[1, -1], [0.5, 0], [-1, -0.5]])
