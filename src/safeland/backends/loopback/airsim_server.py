"""A loopback AirSim RPC server (msgpack-rpc over TCP) that answers from the built-in simulator.

Requests are msgpack arrays ``[0, msgid, method, params]`` and replies
``[1, msgid, error, result]``, as AirSim's rpclib server sends them. It answers the Multirotor
calls the ``airsim`` backend makes, in NED metres relative to ``origin_ned``, rendering
``Scene`` and ``Segmentation`` images of the ``bottom_center`` camera with
:func:`safeland.sim.camera.render`. Segmentation colours come from the client's colour map
(``cosysairsim``'s ``colormap.npy``) or from ``colormap``.
"""

from __future__ import annotations

import math
import re
import socket
import threading
from typing import Any

import msgpack
import numpy as np

from safeland.backends.loopback._server import LoopbackServer
from safeland.backends.loopback.faults import Fault
from safeland.backends.loopback.unrealcv_server import dithered_mask
from safeland.config import EnvConfig
from safeland.sim.scene import Scene

__all__ = ["LoopbackAirSim", "MESHES"]

MESHES = ("FloorGood_1", "FloorBad_1", "Walls")
"""Mesh names of the loopback scene; ``FloorGood_1`` is the safe floor."""


def _vec(x: float, y: float, z: float) -> dict[str, float]:
    return {"x_val": float(x), "y_val": float(y), "z_val": float(z)}


class LoopbackAirSim(LoopbackServer):
    """An AirSim RPC server on ``host:port`` (0 picks a free port) with one vehicle ``""``.

    Args mirror :class:`~safeland.backends.loopback.LoopbackUnrealCV`; ``origin_ned`` is the
    NED position of safeland's origin, ``answer_ping=False`` never answers any call.
    """

    def __init__(
        self,
        config: EnvConfig | None = None,
        *,
        scene: Scene | None = None,
        host: str = "127.0.0.1",
        port: int = 0,
        resolution: tuple[int, int] | None = None,
        mask_scale: int = 4,
        origin_ned: tuple[float, float, float] = (0.0, 0.0, 0.0),
        colormap: np.ndarray | None = None,
        faults: list[Fault] | None = None,
        answer_ping: bool = True,
        lifetime: float = 120.0,
    ):
        super().__init__(config, scene, resolution, mask_scale, faults)
        self.origin = np.asarray(origin_ned, dtype=np.float64)
        if colormap is None:
            from cosysairsim import VehicleClient

            colormap = VehicleClient.simGetSegmentationColorMap()
        self.colormap = np.asarray(colormap)
        self.answer_ping = answer_ping
        m = self.config.motion
        # Walls in NED: north = world y, east = world x, down = -z (floor at d = origin).
        self._lo = self.origin + np.array([m.y_range[0], m.x_range[0], -m.top])
        self._hi = self.origin + np.array([m.y_range[1], m.x_range[1], 0.0])
        self.position = self.origin + np.array([0.0, 0.0, -m.z_range[1]])
        self.orientation = np.array([1.0, 0.0, 0.0, 0.0])  # w, x, y, z
        self.segmentation_ids = {name: 1 + k for k, name in enumerate(MESHES)}
        self.collision = {"has_collided": False, "time_stamp": 0, "object_name": ""}
        self.api_control = False
        self.armed = False
        self.paused = False
        """Whether ``simPause`` paused the simulation (a paused vehicle does not move)."""
        self.wind = np.zeros(3)
        """The wind ``simSetWind`` set, NED m/s."""
        self.winds: list[np.ndarray] = []
        """Every wind ``simSetWind`` set, in order."""
        self.calls: list[str] = []
        """Every method called, in order."""
        self._clock = 0
        self._lock = threading.Lock()
        self._listen(host, port, lifetime)

    # -- state -----------------------------------------------------------------------------
    def world_pose(self) -> tuple[np.ndarray, float]:
        """Position (x east, y north, z up) and yaw of the vehicle as safeland sees them.

        The nose (NED yaw psi, clockwise from north) is the image top, body +y; image right
        (body +x) is psi + 90 degrees, whose world angle from east is -psi.
        """
        n, e, d = self.position - self.origin
        w, x, y, z = self.orientation
        psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return np.array([e, n, -d]), (-psi) % (2.0 * math.pi)

    def _images(self, requests: list[dict]) -> list[dict]:
        position, yaw = self.world_pose()
        image, safe = self.render_view(position, yaw)
        out = []
        for req in requests:
            kind = int(req.get("image_type", 0))
            if kind == 0:
                data = image[0].transpose(1, 2, 0)
            elif kind == 5:
                safe_ids = {
                    i for name, i in self.segmentation_ids.items() if name.startswith("FloorGood")
                }
                safe_color = self.colormap[next(iter(safe_ids))] if safe_ids else (0, 0, 0)
                other = self.colormap[self.segmentation_ids["FloorBad_1"]]
                mask = dithered_mask(safe[0], self.mask_scale)
                data = np.where(mask[..., None], safe_color, other)
            else:
                raise ValueError(f"loopback serves image types 0 and 5, got {kind}")
            data = np.ascontiguousarray(data, dtype=np.uint8)
            out.append({
                "image_data_uint8": data.tobytes(), "image_data_float": [],
                "camera_position": _vec(*self.position), "camera_orientation": dict(
                    zip(("w_val", "x_val", "y_val", "z_val"), map(float, self.orientation),
                        strict=True)),
                "time_stamp": self._clock, "message": "", "pixels_as_float": False,
                "compress": False, "width": data.shape[1], "height": data.shape[0],
                "image_type": kind, "annotation_name": "",
            })  # fmt: skip
        return out

    def _move_by_velocity(self, vx: float, vy: float, vz: float, duration: float,
                          yaw_mode: dict) -> bool:  # fmt: skip
        """Fly body-frame velocity (x forward, y right, z down; the heading at the call turns
        it into NED, as AirSim does) for ``duration`` seconds at the yaw rate of ``yaw_mode``
        (degrees per second, clockwise); stop at the walls (a collision). Nothing moves while
        the simulation is paused. The wind of ``simSetWind`` carries the vehicle along (this
        double's kinematic stand-in for AirSim's drag: the command is relative to the air)."""
        if self.paused:
            return True
        w, x, y, z = self.orientation
        psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        c, s = math.cos(psi), math.sin(psi)
        velocity = np.array([c * vx - s * vy, s * vx + c * vy, vz], dtype=np.float64)
        target = self.position + (velocity + self.wind) * float(duration)
        self.position = np.clip(target, self._lo, self._hi)
        if not np.array_equal(self.position, target):
            self.collision = {"has_collided": True, "time_stamp": self._clock,
                              "object_name": "Walls"}  # fmt: skip
        if yaw_mode.get("is_rate", True):
            psi += math.radians(float(yaw_mode.get("yaw_or_rate", 0.0))) * float(duration)
            self.orientation = np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])
        return True

    def dispatch(self, method: str, params: list[Any]) -> Any:
        """The result of one RPC call (raises for unknown methods)."""
        with self._lock:
            self._clock += 1
            if method == "ping":
                return True
            if method in ("getServerVersion", "getMinRequiredClientVersion"):
                return 4
            if method == "enableApiControl":
                self.api_control = bool(params[0])
                return None
            if method == "isApiControlEnabled":
                return self.api_control
            if method == "armDisarm":
                self.armed = bool(params[0])
                return True
            if method == "simSetSegmentationObjectID":
                pattern, object_id, regex = params[0], int(params[1]), bool(params[2])
                hit = False
                for name in MESHES:
                    if re.fullmatch(pattern, name) if regex else pattern == name:
                        self.segmentation_ids[name] = object_id
                        hit = True
                return hit
            if method == "simSetVehiclePose":
                pose = params[0]
                p, q = pose["position"], pose["orientation"]
                self.position = np.array([p["x_val"], p["y_val"], p["z_val"]], dtype=np.float64)
                self.orientation = np.array(
                    [q["w_val"], q["x_val"], q["y_val"], q["z_val"]], dtype=np.float64
                )
                return None
            if method == "simGetVehiclePose":
                w, x, y, z = self.orientation
                return {
                    "position": _vec(*self.position),
                    "orientation": {
                        "w_val": float(w),
                        "x_val": float(x),
                        "y_val": float(y),
                        "z_val": float(z),
                    },
                }
            if method == "moveToPosition":
                target = np.array(params[:3], dtype=np.float64)
                self.position = np.clip(target, self._lo, self._hi)
                if not np.array_equal(self.position, target):
                    self.collision = {"has_collided": True, "time_stamp": self._clock,
                                      "object_name": "Walls"}  # fmt: skip
                return True
            if method == "simPause":
                self.paused = bool(params[0])
                return None
            if method == "simSetWind":
                v = params[0]
                self.wind = np.array([v["x_val"], v["y_val"], v["z_val"]], dtype=np.float64)
                self.winds.append(self.wind.copy())
                return None
            if method == "moveByVelocityBodyFrame":
                return self._move_by_velocity(*params[:4], params[5])
            if method == "simGetCollisionInfo":
                c = self.collision
                return {"has_collided": c["has_collided"], "normal": _vec(0, 0, 0),
                        "impact_point": _vec(*self.position), "position": _vec(*self.position),
                        "penetration_depth": 0.0, "time_stamp": c["time_stamp"],
                        "object_name": c["object_name"], "object_id": -1}  # fmt: skip
            if method == "simGetImages":
                return self._images(params[0])
        raise ValueError(f"'{method}' method not found")

    # -- wire ------------------------------------------------------------------------------
    def _serve(self, conn: socket.socket) -> None:
        unpacker = msgpack.Unpacker(raw=False)
        packer = msgpack.Packer()
        while (data := self._recv(conn, 65536)) is not None:
            unpacker.feed(data)
            for message in unpacker:
                if not self._handle(conn, packer, message):
                    return

    def _handle(self, conn: socket.socket, packer: msgpack.Packer, message: Any) -> bool:
        if not (isinstance(message, list) and len(message) == 4 and message[0] == 0):
            return True  # notifications and junk are ignored
        _, msgid, method, params = message
        self.calls.append(method)
        if not self.answer_ping:
            return True
        fault = self.plan.pick(method)
        if fault is not None and fault.kind == "close":
            return False
        try:
            reply = [1, msgid, None, self.dispatch(method, list(params))]
        except Exception as exc:
            reply = [1, msgid, str(exc), None]
        if fault is not None and fault.kind == "truncate" and method == "simGetImages":
            for image in reply[3]:
                image["image_data_uint8"] = image["image_data_uint8"][:-7]
        payload = packer.pack(reply)
        if fault is not None and fault.kind in ("garbage", "bad_magic"):
            payload = b"\xc1\xc1\xc1 not msgpack"
        if self._delay(fault):
            return False
        conn.sendall(payload)
        return True
