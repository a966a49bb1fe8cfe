"""What the loopback servers share: the scene they render, the listener, one thread per
connection, fault bookkeeping and the lifetime timer. Subclasses speak the wire format."""
# The loopback level, like the thesis's Unreal level, has no safe floor beyond its walls.

from __future__ import annotations

import socket
import threading
from typing import TypeVar

import numpy as np

from safeland.backends.loopback.faults import Fault, FaultPlan
from safeland.config import CameraConfig, EnvConfig
from safeland.sim.camera import clear_beyond_walls, render
from safeland.sim.motion import flight_area
from safeland.sim.scene import Scene
from safeland.sim.scenes.make import make_scene

__all__ = ["LoopbackServer"]

_S = TypeVar("_S", bound="LoopbackServer")


class LoopbackServer:
    """Base of the loopback servers.

    ``__init__`` sets the rendering state (``config``, ``scene``, ``camera`` at ``resolution``,
    ``mask_scale``, the fault ``plan``); the subclass then sets its own state and calls
    :meth:`_listen`, which opens the listener and starts accepting. Each connection is served
    by :meth:`_serve` in its own thread, and closed and forgotten when that returns.
    """

    def __init__(
        self,
        config: EnvConfig | None,
        scene: Scene | None,
        resolution: tuple[int, int] | None,
        mask_scale: int,
        faults: list[Fault] | None,
    ):
        self.config = config or EnvConfig()
        self.scene = scene or make_scene(self.config.scene)
        w, h = resolution or (self.config.camera.width, self.config.camera.height)
        self.camera = CameraConfig(fov_deg=self.config.camera.fov_deg, width=w, height=h)
        self.mask_scale = int(mask_scale)
        self.plan = FaultPlan(faults)

    def render_view(self, position: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """The built-in render (image ``(1, 3, H, W)``, safe ``(1, H, W)``) of the camera at
        world ``position`` ``(3,)`` and ``yaw``, with no safe floor beyond the walls."""
        pose, heading = np.asarray(position, dtype=np.float64)[None], np.array([yaw])
        image, safe = render(self.scene, pose, heading, self.camera)
        walls = flight_area(self.config.motion, self.scene.walls)
        return image, clear_beyond_walls(safe, pose, heading, self.camera, walls)

    def _listen(self, host: str, port: int, lifetime: float) -> None:
        """Listen on ``host:port`` (0 picks a free port), stop after ``lifetime`` seconds."""
        self._stop = threading.Event()
        self._listener = socket.create_server((host, port))
        self._listener.settimeout(0.1)
        self.host, self.port = self._listener.getsockname()[:2]
        self.connections = 0
        """How many connections were accepted."""
        self._conns: list[socket.socket] = []
        self._timer = threading.Timer(lifetime, self.stop)
        self._timer.daemon = True
        self._timer.start()
        threading.Thread(target=self._accept_loop, daemon=True).start()

    # -- lifecycle -----------------------------------------------------------------------
    def __enter__(self: _S) -> _S:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def stop(self) -> None:
        """Close the listener and every connection; idempotent."""
        self._stop.set()
        self._timer.cancel()
        try:
            self._listener.close()
        except OSError:
            pass
        for conn in list(self._conns):
            try:
                conn.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            conn.close()

    # -- wire ----------------------------------------------------------------------------
    def _accept_loop(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            self.connections += 1
            self._conns.append(conn)
            threading.Thread(target=self._connection, args=(conn,), daemon=True).start()

    def _connection(self, conn: socket.socket) -> None:
        conn.settimeout(0.1)
        try:
            self._serve(conn)
        except OSError:
            return
        finally:
            try:
                conn.close()
            finally:
                if conn in self._conns:
                    self._conns.remove(conn)

    def _serve(self, conn: socket.socket) -> None:
        """Answer requests on ``conn`` until it closes, the server stops or a fault drops it."""
        raise NotImplementedError

    def _recv(self, conn: socket.socket, n: int) -> bytes | None:
        """Up to ``n`` bytes from ``conn``, as soon as any arrive; ``None`` once the server
        stops or the peer closes."""
        while not self._stop.is_set():
            try:
                chunk = conn.recv(n)
            except TimeoutError:
                continue
            except OSError:
                return None
            return chunk or None
        return None

    def _delay(self, fault: Fault | None) -> bool:
        """Wait out a ``delay`` fault; ``True`` when the server stopped meanwhile."""
        return fault is not None and fault.kind == "delay" and self._stop.wait(fault.delay)
