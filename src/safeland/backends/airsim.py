"""The ``airsim`` backend: a multirotor in AirSim (thesis future work, ch. 6.2).

It uses the ``cosysairsim`` client from PyPI (``pip install 'safeland[airsim]'``; Cosys-AirSim,
the maintained fork with AirSim's API) or an importable ``airsim`` module. Per env one vehicle
(``AirSimOptions.vehicles``), driven through the Multirotor API:

* connect: ``ping`` (what ``confirmConnection`` checks), ``enableApiControl``, ``armDisarm``;
  the safe meshes get ``simSetSegmentationObjectID(regex, safe_id, True)``, all others id 0;
* reset: ``simSetVehiclePose(pose, ignore_collision=True)``;
* move: ``moveToPositionAsync(x, y, z, velocity).get()`` to the lattice target (NED), then
  ``simGetVehiclePose`` and ``simGetCollisionInfo``: a collision is a new collision event or an
  end more than ``collision_tolerance`` from the target;
* sense: ``simGetImages`` from ``bottom_center``: uncompressed ``Scene`` and ``Segmentation``;
  safe pixels have the segmentation colour of ``safe_id``.

Positions are converted between safeland's frame (x east, y north, z up, metres) and NED at
the boundary (:mod:`safeland.backends.conversions`). msgpack-rpc matches replies to requests by
id, so a late reply is dropped by the client; a failed call (timeout, closed connection,
refused dial, a malformed reply) drops the client (rpc-msgpack would otherwise re-dial by itself
once its stream breaks, with the call in flight lost), dials a fresh one and repeats the call (all
calls are absolute), up to ``attempts`` tries, then raises :class:`BackendConnectionError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from safeland.backends.base import Backend
from safeland.backends.connection import BackendConnectionError, with_retries
from safeland.backends.conversions import (
    ned_to_world,
    ned_yaw_to_world_yaw,
    quaternion_wxyz_to_yaw,
    vector_to_ned,
    world_to_ned,
    world_yaw_to_ned_yaw,
    yaw_to_quaternion_wxyz,
)
from safeland.backends.images import ImageDecodeError, color_mask, fit_to_camera
from safeland.backends.settings import AirSimOptions, backend_options
from safeland.config import CameraConfig, ConfigError, EnvConfig

__all__ = ["AirSimBackend", "import_airsim", "decode_uncompressed"]

BACKEND = "airsim"


def import_airsim() -> Any:
    """The ``cosysairsim`` module, else ``airsim``; ImportError naming the extra otherwise."""
    try:
        import cosysairsim as module
    except ImportError:
        try:
            import airsim as module
        except ImportError:
            raise ImportError(
                "the airsim backend needs an AirSim client: pip install 'safeland[airsim]' "
                "(cosysairsim), or make an 'airsim' module importable"
            ) from None
    return module


def decode_uncompressed(response: Any, bgr: bool = False) -> np.ndarray:
    """``(H, W, 3)`` uint8 of an uncompressed AirSim ``ImageResponse``."""
    try:
        data = response.image_data_uint8
        h, w = int(response.height), int(response.width)
    except (AttributeError, TypeError, ValueError):
        raise ImageDecodeError(f"not an ImageResponse: {str(response)[:80]!r}") from None
    if not isinstance(data, (bytes, bytearray)) or h < 1 or w < 1 or len(data) != h * w * 3:
        size = len(data) if isinstance(data, (bytes, bytearray, list)) else type(data).__name__
        raise ImageDecodeError(
            f"uncompressed image of {w} x {h} x 3 expected {h * w * 3} bytes, got {size}"
        )
    rgb = np.frombuffer(bytes(data), dtype=np.uint8).reshape(h, w, 3)
    return rgb[..., ::-1].copy() if bgr else rgb.copy()


def _set_pose(client: Any, pose: Any, vehicle: str) -> None:
    client.simSetVehiclePose(pose, True, vehicle)


def _move_to(client: Any, ned: tuple, velocity: float, yaw_mode: Any, vehicle: str) -> None:
    n, e, d = ned
    future = client.moveToPositionAsync(n, e, d, velocity, yaw_mode=yaw_mode, vehicle_name=vehicle)
    future.get()  # join() would swallow a timeout; get() raises it


def _move_by_velocity(client: Any, body: tuple, duration: float, yaw_mode: Any,
                      vehicle: str) -> None:  # fmt: skip
    forward, right, down = body
    future = client.moveByVelocityBodyFrameAsync(
        forward, right, down, duration, yaw_mode=yaw_mode, vehicle_name=vehicle
    )
    future.get()


def _fetch_images(client: Any, requests: list, vehicle: str, bgr: bool) -> tuple:
    responses = client.simGetImages(requests, vehicle)
    if len(responses) != 2:
        raise ImageDecodeError(f"expected 2 images, got {len(responses)}")
    return decode_uncompressed(responses[0], bgr), decode_uncompressed(responses[1], bgr)


class _AirSimConnection:
    """The RPC client with bounded re-dialling."""

    def __init__(self, module: Any, options: AirSimOptions):
        self.module, self.options = module, options
        self.client: Any = None
        self.dials = 0
        """How many clients were opened (1 when nothing went wrong)."""
        self.failures: list[str] = []
        """Every failed try, ``"call: error"``, oldest first."""

    def _error(self, message: str) -> BackendConnectionError:
        return BackendConnectionError(BACKEND, self.options.host, self.options.port, message)

    def _dial(self) -> Any:
        opts = self.options
        client = self.module.MultirotorClient(
            ip=opts.host, port=opts.port, timeout_value=opts.timeout
        )
        try:
            # confirmConnection without its prints: ping, then take control and arm.
            if not client.ping():
                raise ConnectionError("ping returned false")
            for vehicle in opts.vehicles:
                client.enableApiControl(True, vehicle)
                client.armDisarm(True, vehicle)
        except BaseException:
            self._close_client(client)
            raise
        self.dials += 1
        return client

    @staticmethod
    def _close_client(client: Any) -> None:
        rpc = getattr(client, "client", None)
        if rpc is None:
            return
        # rpc-msgpack's read loop fails when its stream closes and its transport then dials
        # again, even after close(): forbid that reconnect first.
        transport = getattr(rpc, "_transport", None)
        if transport is not None and hasattr(transport, "_reconnect_limit"):
            transport._reconnect_limit = 0
        try:
            rpc.close()
        finally:
            loop = getattr(rpc, "_loop", None)
            if loop is not None and hasattr(loop, "dettach_periodic_callback"):
                loop.dettach_periodic_callback()

    def drop(self) -> None:
        if self.client is not None:
            self._close_client(self.client)
            self.client = None

    def call(self, what: str, fn: Callable[[Any], Any]) -> Any:
        """``fn(client)``, re-dialling on failure; ``what`` names it in errors."""
        opts = self.options

        def try_once() -> Any:
            if self.client is None:
                self.client = self._dial()
            return fn(self.client)

        return with_retries(
            try_once,
            opts,
            what=what,
            fatal=ConfigError,
            retry_on=Exception,  # msgpackrpc errors, OSError, malformed replies
            drop=self.drop,
            failures=self.failures,
            error=lambda last: self._error(
                f"{what} failed {opts.attempts} time(s) (timeout {opts.timeout} s each); "
                f"last: {last}"
            ),
        )


class AirSimBackend(Backend):
    """MAVs as AirSim multirotors, one vehicle per env."""

    name = BACKEND

    def __init__(self, camera: CameraConfig, num_envs: int, options: AirSimOptions):
        self.camera = camera
        self.num_envs = int(num_envs)
        self.options = options
        if len(options.vehicles) != self.num_envs:
            raise ConfigError(
                f"AirSimOptions.vehicles must name one vehicle per env ({self.num_envs}), got "
                f"{options.vehicles!r}"
            )
        self.module = import_airsim()
        self.connection = _AirSimConnection(self.module, options)
        try:
            self.safe_color = self._safe_color()
            self.connection.call("simSetSegmentationObjectID", self._set_segmentation_ids)
            self._position = np.zeros((self.num_envs, 3))
            self._yaw = np.zeros(self.num_envs)
            self._velocity = np.zeros((self.num_envs, 3))
            self._stamp = np.zeros(self.num_envs, dtype=np.int64)
            for i in range(self.num_envs):
                self._position[i], self._yaw[i] = self._pose(i)
                self._stamp[i] = self._collision(i)[1]
        except BaseException:
            self.close()
            raise

    # -- setup ---------------------------------------------------------------------------
    def _safe_color(self) -> tuple[int, int, int]:
        opts = self.options
        if opts.safe_color is not None:
            return tuple(int(c) for c in opts.safe_color)  # type: ignore[return-value]
        colormap = getattr(self.module.VehicleClient, "simGetSegmentationColorMap", None)
        if colormap is None:
            raise ConfigError(
                "AirSimOptions.safe_color must be given (r, g, b): this AirSim client has no "
                "simGetSegmentationColorMap to look up the colour of safe_segmentation_id"
            )
        return tuple(int(c) for c in colormap()[opts.safe_segmentation_id])  # type: ignore

    def _set_segmentation_ids(self, client: Any) -> None:
        client.simSetSegmentationObjectID("[\\w]*", 0, True)
        for pattern in self.options.safe_meshes:
            client.simSetSegmentationObjectID(pattern, self.options.safe_segmentation_id, True)

    # -- calls ---------------------------------------------------------------------------
    def _vehicle(self, i: int) -> str:
        return self.options.vehicles[i]

    def _pose(self, i: int) -> tuple[np.ndarray, float]:
        pose = self.connection.call(
            "simGetVehiclePose", lambda c: c.simGetVehiclePose(self._vehicle(i))
        )
        try:
            p, q = pose.position, pose.orientation
            ned = np.array([p.x_val, p.y_val, p.z_val], dtype=np.float64)
            ned_yaw = quaternion_wxyz_to_yaw(q.w_val, q.x_val, q.y_val, q.z_val)
        except (AttributeError, TypeError, ValueError):
            raise BackendConnectionError(
                BACKEND, self.options.host, self.options.port, f"malformed pose {pose!r:.80}"
            ) from None
        return ned_to_world(ned, self.options.origin_ned), ned_yaw_to_world_yaw(ned_yaw)

    def _collision(self, i: int) -> tuple[bool, int]:
        info = self.connection.call(
            "simGetCollisionInfo", lambda c: c.simGetCollisionInfo(self._vehicle(i))
        )
        return bool(info.has_collided), int(info.time_stamp)

    def set_poses(self, index: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> None:
        m = self.module
        for j, i in enumerate(np.asarray(index, dtype=np.int64).reshape(-1)):
            n, e, d = world_to_ned(position[j], self.options.origin_ned)
            w, x, y, z = yaw_to_quaternion_wxyz(world_yaw_to_ned_yaw(float(yaw[j])))
            pose = m.Pose(m.Vector3r(float(n), float(e), float(d)), m.Quaternionr(x, y, z, w))
            self.connection.call(
                "simSetVehiclePose", partial(_set_pose, pose=pose, vehicle=self._vehicle(i))
            )
            self._position[i], self._yaw[i] = self._pose(i)
            self._stamp[i] = self._collision(i)[1]

    def move(self, delta: np.ndarray) -> np.ndarray:
        opts = self.options
        collided = np.zeros(self.num_envs, dtype=bool)
        for i in range(self.num_envs):
            target = self._position[i] + delta[i]
            n, e, d = (float(v) for v in world_to_ned(target, opts.origin_ned))
            yaw_deg = math.degrees(world_yaw_to_ned_yaw(self._yaw[i]))
            yaw_mode = self.module.YawMode(is_rate=False, yaw_or_rate=yaw_deg)
            self.connection.call(
                "moveToPositionAsync",
                partial(_move_to, ned=(n, e, d), velocity=opts.velocity, yaw_mode=yaw_mode,
                        vehicle=self._vehicle(i)),
            )  # fmt: skip
            self._position[i], _ = self._pose(i)
            hit, stamp = self._collision(i)
            new_hit = hit and stamp > self._stamp[i]
            self._stamp[i] = max(self._stamp[i], stamp)
            miss = float(np.linalg.norm(self._position[i] - target))
            collided[i] = new_hit or miss > opts.collision_tolerance
        return collided

    def fly(
        self,
        delta: np.ndarray,
        yaw: np.ndarray,
        setpoint: np.ndarray,
        duration: float,
        wind: np.ndarray | None = None,
    ) -> np.ndarray:
        """The continuous task's control period (``AirSimOptions.continuous_control``): the
        integrated pose (the interface's default), or the set-point flown by AirSim's own
        controller with ``moveByVelocityBodyFrameAsync`` for ``duration`` seconds, the
        simulation unpaused only for it. AirSim's body frame is x forward (the image top,
        safeland's body +y), y right (body +x), z down; its yaw rate turns clockwise, degrees
        per second. A collision is a new entry of ``simGetCollisionInfo``.

        With the wind on, each vehicle's wind of the period goes to AirSim's physics first,
        ``simSetWind`` in NED m/s (one wind for the whole world in AirSim, so it is set
        before each vehicle flies); with it off, AirSim's wind is left as its settings
        have it."""
        if self.options.continuous_control == "pose":
            return super().fly(delta, yaw, setpoint, duration, wind)
        m = self.module
        collided = np.zeros(self.num_envs, dtype=bool)
        for i in range(self.num_envs):
            bx, by, vz, rate = (float(v) for v in setpoint[i])
            yaw_mode = m.YawMode(is_rate=True, yaw_or_rate=-math.degrees(rate))
            before = self._position[i].copy()
            if wind is not None:
                n, e, d = vector_to_ned(wind[i])
                vector = m.Vector3r(float(n), float(e), float(d))
                self.connection.call("simSetWind", lambda c, v=vector: c.simSetWind(v))
            self.connection.call("simPause", lambda c: c.simPause(False))
            self.connection.call(
                "moveByVelocityBodyFrameAsync",
                partial(_move_by_velocity, body=(by, bx, -vz), duration=float(duration),
                        yaw_mode=yaw_mode, vehicle=self._vehicle(i)),
            )  # fmt: skip
            self.connection.call("simPause", lambda c: c.simPause(True))
            self._position[i], self._yaw[i] = self._pose(i)
            self._velocity[i] = (self._position[i] - before) / float(duration)
            hit, stamp = self._collision(i)
            collided[i] = hit and stamp > self._stamp[i]
            self._stamp[i] = max(self._stamp[i], stamp)
        return collided

    def velocities(self) -> np.ndarray | None:
        """The mean velocity of each vehicle over the last control period, in ``velocity``
        mode (None in ``pose`` mode)."""
        return self._velocity if self.options.continuous_control == "velocity" else None

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        return self._position, self._yaw

    def render(self, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        m, opts = self.module, self.options
        w, h = self.camera.width, self.camera.height
        envs = range(self.num_envs) if index is None else np.asarray(index).reshape(-1)
        images = np.empty((len(envs), 3, h, w), dtype=np.uint8)
        safe = np.empty((len(envs), h, w), dtype=np.float32)
        requests = [
            m.ImageRequest(opts.camera, m.ImageType.Scene, False, False),
            m.ImageRequest(opts.camera, m.ImageType.Segmentation, False, False),
        ]

        for j, i in enumerate(envs):
            scene, seg = self.connection.call(
                "simGetImages",
                partial(_fetch_images, requests=requests, vehicle=self._vehicle(i), bgr=opts.bgr),
            )
            rgb = fit_to_camera(scene, w, h)
            images[j] = np.clip(np.rint(rgb), 0, 255).astype(np.uint8).transpose(2, 0, 1)
            is_safe = color_mask(seg, [self.safe_color], opts.color_tolerance)
            safe[j] = np.clip(fit_to_camera(is_safe.astype(np.float32), w, h), 0.0, 1.0)
        return images, safe

    def close(self) -> None:
        conn = getattr(self, "connection", None)
        if conn is not None:
            conn.drop()


def create(config: EnvConfig, num_envs: int, options: AirSimOptions | None = None,
           **fields: Any) -> AirSimBackend:  # fmt: skip
    """An :class:`AirSimBackend` from ``options`` and/or :class:`AirSimOptions` fields."""
    opts = backend_options("airsim", options, **fields)
    return AirSimBackend(config.camera, num_envs, opts)
