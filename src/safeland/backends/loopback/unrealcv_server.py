"""A loopback UnrealCV server that answers from the built-in simulator's state.

It speaks UnrealCV's wire format: every message is a frame ``uint32 magic 0x9E2B83C1``,
``uint32 payload length``, payload; the server greets each connection with
``connected to <project>``; requests are ``"<id>:<command>"`` and replies ``"<id>:<reply>"``.
It answers the commands the thesis's code uses, in Unreal units (centimetres, left-handed,
x forward, y right, z up; rotations pitch, yaw, roll in degrees), rendering with
:func:`safeland.sim.camera.render` over the scene of an :class:`~safeland.config.EnvConfig`.

The object mask is drawn at ``mask_scale`` times the lit resolution: each lit pixel becomes a
``mask_scale x mask_scale`` block holding as many ``FloorGood`` pixels as the built-in safe
fraction of that pixel asks for (rounded with the residual carried on in raster order, so the
whole image's safe fraction matches to ``0.5 / (mask_scale**2 * W * H)``), like a binary engine
mask rendered at a higher resolution.
"""

from __future__ import annotations

import argparse
import io
import math
import re
import socket
import struct
import threading

import numpy as np

from safeland.backends.loopback._server import LoopbackServer
from safeland.backends.loopback.faults import Fault
from safeland.config import EnvConfig
from safeland.sim.scene import Scene

__all__ = ["LoopbackUnrealCV", "MAGIC", "OBJECT_COLORS", "dithered_mask", "encode_png"]

MAGIC = 0x9E2B83C1
"""UnrealCV's frame magic (Unreal's ``FNFSMessageHeader``)."""
OBJECT_COLORS = {"FloorGood": (0, 200, 0), "FloorBad": (200, 0, 0)}
"""Object-mask colours of the loopback scene's objects (safe and unsafe floor)."""

_CAMERA_RE = re.compile(r"^(vget|vset) /camera/(\d+)/(\w+)\s*(.*)$")
_OBJECT_RE = re.compile(r"^vget /object/([^/\s]+)/color$")


def encode_png(rgb: np.ndarray, alpha: bool = False) -> bytes:
    """PNG bytes of an ``(H, W, 3)`` uint8 image (RGBA with opaque alpha if ``alpha``)."""
    from PIL import Image

    img = Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), mode="RGB")
    if alpha:
        img = img.convert("RGBA")
    buf = io.BytesIO()
    img.save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def dithered_mask(safe: np.ndarray, scale: int) -> np.ndarray:
    """``(H * scale, W * scale)`` bool mask whose ``scale x scale`` blocks hold
    ``safe`` ``(H, W)`` fractions of True, rounding errors carried on in raster order."""
    h, w = safe.shape
    k2 = scale * scale
    cum = np.rint(np.cumsum(np.asarray(safe, dtype=np.float64).ravel() * k2))
    counts = np.clip(np.diff(cum, prepend=0.0), 0, k2).astype(np.int64)
    blocks = np.arange(k2)[None, :] < counts[:, None]  # (H*W, k2)
    return blocks.reshape(h, w, scale, scale).transpose(0, 2, 1, 3).reshape(h * scale, w * scale)


class LoopbackUnrealCV(LoopbackServer):
    """An UnrealCV server on ``host:port`` (port 0 picks a free one) over the built-in scene.

    Args:
        config: the scene, camera field of view and walls (default :class:`EnvConfig`).
        resolution: ``(width, height)`` of the lit image; default the config's camera.
        mask_scale: the object mask's resolution as a multiple of the lit one.
        faults: :class:`Fault` s to inject.
        handshake: ``False`` accepts connections but never greets them.
        lifetime: seconds after which the server stops itself.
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
        faults: list[Fault] | None = None,
        handshake: bool = True,
        lifetime: float = 120.0,
    ):
        super().__init__(config, scene, resolution, mask_scale, faults)
        self.handshake = handshake
        m = self.config.motion
        # Walls and ceiling in Unreal centimetres (y flips), floor at z = 0.
        self._lo = np.array([m.x_range[0] * 100, -m.y_range[1] * 100, 0.0])
        self._hi = np.array([m.x_range[1] * 100, -m.y_range[0] * 100, m.top * 100])
        self.location = np.array([0.0, 0.0, m.z_range[1] * 100])
        self.rotation = np.array([-90.0, -90.0, 0.0])
        self._state_lock = threading.Lock()
        self.requests: list[str] = []
        """Every command received, in order."""
        self._listen(host, port, lifetime)

    # -- state as the built-in simulator sees it -------------------------------------------
    def world_pose(self) -> tuple[np.ndarray, float]:
        """Position (metres, x east, y north, z up) and yaw (radians) of the camera.

        Unreal's y axis points the other way; with pitch -90 the image's right edge is the
        camera's right axis, at Unreal yaw + 90 degrees, and safeland's yaw is the direction
        of image right.
        """
        ux, uy, uz = self.location / 100.0
        right = math.radians(self.rotation[1] + 90.0)
        yaw = math.atan2(-math.sin(right), math.cos(right))
        return np.array([ux, -uy, uz]), yaw % (2.0 * math.pi)

    def _render(self) -> tuple[np.ndarray, np.ndarray]:
        position, yaw = self.world_pose()
        image, safe = self.render_view(position, yaw)
        return image[0].transpose(1, 2, 0), safe[0]

    # -- commands ------------------------------------------------------------------------
    def answer(self, command: str) -> bytes:
        """The reply payload (without id) to one command."""
        obj = _OBJECT_RE.match(command)
        if obj:
            color = OBJECT_COLORS.get(obj.group(1))
            if color is None:
                return b"error Can not find object " + obj.group(1).encode()
            return "(R={},G={},B={},A=255)".format(*color).encode()
        cam = _CAMERA_RE.match(command)
        if not cam or cam.group(2) != "0":
            return b"error Can not find a handler for this request"
        verb, attr, args = cam.group(1), cam.group(3), cam.group(4).split()
        with self._state_lock:
            if verb == "vget" and attr == "location":
                return " ".join(repr(float(v)) for v in self.location).encode()
            if verb == "vget" and attr == "rotation":
                return " ".join(repr(float(v)) for v in self.rotation).encode()
            if verb == "vget" and attr == "lit" and args == ["png"]:
                image, _ = self._render()
                return encode_png(image, alpha=True)
            if verb == "vget" and attr == "object_mask" and args == ["png"]:
                _, safe = self._render()
                mask = dithered_mask(safe, self.mask_scale)
                rgb = np.where(mask[..., None], OBJECT_COLORS["FloorGood"],
                               OBJECT_COLORS["FloorBad"]).astype(np.uint8)  # fmt: skip
                return encode_png(rgb)
            try:
                values = np.array([float(a) for a in args])
            except ValueError:
                return b"error invalid number in " + command.encode()
            if verb == "vset" and attr == "pose" and values.size == 6:
                self.location, self.rotation = values[:3].copy(), values[3:].copy()
                return b"ok"
            if verb == "vset" and attr == "location" and values.size == 3:
                self.location = values.copy()
                return b"ok"
            if verb == "vset" and attr == "rotation" and values.size == 3:
                self.rotation = values.copy()
                return b"ok"
            if verb == "vset" and attr == "moveto" and values.size == 3:
                # Sweep: stop at the walls, the ceiling and the floor (sliding along them).
                self.location = np.clip(values, self._lo, self._hi)
                return b"ok"
        return b"error Can not find a handler for this request"

    # -- wire ----------------------------------------------------------------------------
    def _recv_exact(self, conn: socket.socket, n: int) -> bytes | None:
        data = b""
        while len(data) < n:
            chunk = self._recv(conn, n - len(data))
            if chunk is None:
                return None
            data += chunk
        return data

    @staticmethod
    def _frame(payload: bytes, magic: int = MAGIC) -> bytes:
        return struct.pack("<II", magic, len(payload)) + payload

    def _serve(self, conn: socket.socket) -> None:
        if not self.handshake:
            while not self._stop.is_set() and self._recv_exact(conn, 1) is not None:
                pass
            return
        conn.sendall(self._frame(b"connected to safeland-loopback"))
        while not self._stop.is_set():
            header = self._recv_exact(conn, 8)
            if header is None:
                return
            magic, size = struct.unpack("<II", header)
            body = self._recv_exact(conn, size) if magic == MAGIC else None
            if body is None:
                return
            msg_id, _, command = body.partition(b":")
            command_text = command.decode("utf-8", errors="replace")
            self.requests.append(command_text)
            fault = self.plan.pick(command_text)
            if fault is not None and fault.kind == "close":
                return
            payload = self.answer(command_text)
            if fault is not None and fault.kind == "truncate":
                payload = payload[: len(payload) // 2]
            if fault is not None and fault.kind == "garbage":
                payload = b"\x00\xff garbage \xfe"
            reply = self._frame(msg_id + b":" + payload,
                                magic=0xDEADBEEF if fault and fault.kind == "bad_magic"
                                else MAGIC)  # fmt: skip
            if self._delay(fault):
                return
            conn.sendall(reply * (2 if fault is not None and fault.kind == "duplicate" else 1))


def main(argv: list[str] | None = None) -> int:
    """Serve the default checkerboard scene until interrupted or ``--lifetime`` runs out."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=9000)
    parser.add_argument("--width", type=int, default=64)
    parser.add_argument("--height", type=int, default=64)
    parser.add_argument("--lifetime", type=float, default=3600.0)
    args = parser.parse_args(argv)
    cfg = EnvConfig().replace(camera__width=args.width, camera__height=args.height)
    server = LoopbackUnrealCV(cfg, port=args.port, lifetime=args.lifetime)
    print(f"loopback UnrealCV server on {server.host}:{server.port}", flush=True)
    try:
        while not server._stop.wait(0.5):
            pass
    except KeyboardInterrupt:
        server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
