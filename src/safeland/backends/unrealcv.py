"""The ``unrealcv`` backend: the thesis's setup, an Unreal Engine build with the UnrealCV plugin.

It speaks to the engine through the PyPI ``unrealcv`` client (``pip install
'safeland[unrealcv]'``) with the commands the thesis's code uses::

    vget /object/{name}/color           colour of each safe object in the object mask
    vset /camera/{id}/pose x y z p y r  reset (teleport), centimetres and degrees
    vset /camera/{id}/moveto x y z      a lattice move; it sweeps, so it stops at obstacles
    vget /camera/{id}/location          where the move ended (a collision: more than
                                        ``collision_tolerance`` from the target)
    vget /camera/{id}/lit png           the camera image
    vget /camera/{id}/object_mask png   the object mask; safe pixels have a safe object's colour

Two faults of the client are handled here rather than by rewriting it. ``Client.connect``
blocks without a timeout on the dial and on the handshake, and the client never re-dials: on
a dead socket its receive thread re-reads the same socket for about a minute. And a reply that
comes after ``request`` timed out stays in the client's queue and is returned as the answer to
the next request. So every failed try (timeout, closed connection, malformed frame, an image
that does not decode) drops the whole client, dials a fresh one, and repeats the command;
every command is absolute (a pose, a target, a read), so repeating it is safe. After
``attempts`` tries the backend raises :class:`BackendConnectionError` naming the host and port.
Worst case per request: ``attempts * 2 * timeout`` plus the backoff waits.
"""

from __future__ import annotations

import os
import socket
import struct
import subprocess
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from safeland.backends.base import Backend
from safeland.backends.connection import BackendConnectionError, with_retries
from safeland.backends.conversions import (
    unreal_to_world_location,
    world_to_unreal_location,
    world_yaw_to_unreal_rotation,
)
from safeland.backends.images import (
    ImageDecodeError,
    color_mask,
    decode_png,
    fit_to_camera,
    parse_unreal_color,
)
from safeland.backends.settings import UnrealCVOptions, backend_options
from safeland.config import CameraConfig, ConfigError, EnvConfig

__all__ = ["UnrealCVBackend", "UnrealCVConnection", "UnrealCVCommandError", "write_unrealcv_ini"]

BACKEND = "unrealcv"


def _import_unrealcv() -> Any:
    try:
        import unrealcv
    except ImportError as exc:
        raise ImportError(
            f"the unrealcv backend needs the unrealcv client: pip install 'safeland[unrealcv]' "
            f"({exc})"
        ) from None
    return unrealcv


class UnrealCVCommandError(RuntimeError):
    """The engine answered a command with an error (not retried: it would answer the same)."""


class _ReplyError(ValueError):
    """A reply that cannot be the answer to the command (retried after a re-dial)."""


class _FrameTooLarge(Exception):
    """A frame header announced more bytes than an image of the camera's size can take."""


_MAGIC = 0x9E2B83C1
"""First four bytes of every UnrealCV frame (uint32), then the payload size (uint32)."""


def max_frame_bytes(camera: CameraConfig, options: UnrealCVOptions) -> int:
    """Largest UnrealCV frame read: an uncompressed 4-channel float32 image (16 bytes a
    pixel, more than a PNG or ``.npy`` of it takes) of the larger of the camera and the window
    ``resolution``, plus 1 MiB; ``options.max_frame_bytes`` when set."""
    if options.max_frame_bytes is not None:
        return options.max_frame_bytes
    pixels = max(camera.width * camera.height, options.resolution[0] * options.resolution[1])
    return 16 * pixels + (1 << 20)


def read_frame(sock: socket.socket, max_bytes: int) -> bytes | None:
    """The payload of one UnrealCV frame from ``sock``; None on a closed connection, a
    timeout or a bad magic number. A size over ``max_bytes`` raises :class:`_FrameTooLarge`
    before a byte of the payload is read."""

    def exact(n: int) -> bytes | None:
        chunks, left = [], n
        while left:
            chunk = sock.recv(min(left, 1 << 20))
            if not chunk:
                return None
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)

    try:
        head = exact(8)
        if head is None:
            return None
        magic, size = struct.unpack("<II", head)
        if magic != _MAGIC:
            return None
        if size > max_bytes:
            raise _FrameTooLarge(
                f"the engine announced a frame of {size} bytes, over the {max_bytes} an image "
                "of the camera's size can take (UnrealCVOptions.max_frame_bytes)"
            )
        return exact(size)
    except OSError:  # timeouts included
        return None


def _bounded_client_class() -> type:
    """A subclass of ``unrealcv.Client`` that dials and shakes hands within a timeout and
    reports a dead connection at once instead of re-reading it for a minute."""
    unrealcv = _import_unrealcv()

    class BoundedClient(unrealcv.Client):
        RECONNECT_ATTEMPTS = 0

        def connect_within(self, timeout: float) -> None:
            sock = socket.create_connection(self.endpoint, timeout=timeout)
            try:
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                sock.settimeout(timeout)
                message = read_frame(sock, self.max_frame_bytes)  # None: timeout, bad frame
                if message is None or not message.startswith(b"connected"):
                    raise ConnectionError(
                        f"no UnrealCV handshake within {timeout:g} s"
                        if message is None
                        else f"unexpected handshake {message[:60]!r}"
                    )
                sock.settimeout(None)  # replies are timed by request(timeout=...)
            except BaseException:
                sock.close()
                raise
            self.sock = sock
            # The capability query of the base class waits 15 s on old servers; skip it.
            self._command_capabilities_checked = True
            self.t = threading.Thread(target=self.receive_loop_queue, daemon=True)
            self.t.start()

        max_frame_bytes = 1 << 20

        def receive(self):
            sock = self.sock
            try:
                message = read_frame(sock, self.max_frame_bytes) if sock is not None else None
            except _FrameTooLarge as exc:
                self.recv_data_q.put(ConnectionError(str(exc)))
                return None
            if not message:
                self.recv_data_q.put(ConnectionError("connection closed or malformed frame"))
                return None
            return message

        def raw_message_handler(self, raw_message):
            try:
                return super().raw_message_handler(raw_message)
            except AssertionError as exc:  # message id mismatch
                return ConnectionError(str(exc))

        def drop(self) -> None:
            # An idle receive thread waits on recv_num_q: None ends it before the socket goes.
            self.recv_num_q.put(None)
            sock, self.sock = self.sock, None
            if sock is not None:
                try:
                    sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
                sock.close()

    return BoundedClient


class UnrealCVConnection:
    """One UnrealCV endpoint: requests with a timeout, re-dialling on every failed try."""

    def __init__(self, host: str, port: int, options: UnrealCVOptions, max_frame: int = 1 << 24):
        self.host, self.port, self.options = host, int(port), options
        self.max_frame = int(max_frame)
        """Largest frame read (:func:`max_frame_bytes`)."""
        self._client_cls = _bounded_client_class()
        self._client: Any = None
        self.dials = 0
        """How many connections were opened (1 when nothing went wrong)."""
        self.failures: list[str] = []
        """Every failed try, ``"command: error"``, oldest first."""

    def _error(self, message: str) -> BackendConnectionError:
        return BackendConnectionError(BACKEND, self.host, self.port, message)

    def _dial(self) -> Any:
        client = self._client_cls((self.host, self.port))
        client.max_frame_bytes = self.max_frame
        client.connect_within(self.options.timeout)
        self.dials += 1
        return client

    def drop(self) -> None:
        """Close the connection (the next request dials a fresh one)."""
        if self._client is not None:
            self._client.drop()
            self._client = None

    def request(self, command: str, parse: Callable[[Any], Any] = lambda r: r) -> Any:
        """Send ``command`` and return ``parse(reply)``.

        A try fails on a timeout, a closed connection, a malformed frame or a reply ``parse``
        rejects; the connection is then dropped and re-dialled (with backoff) up to
        ``attempts`` tries. A reply starting with ``error`` raises
        :class:`UnrealCVCommandError` at once.
        """
        opts = self.options

        def try_once() -> Any:
            if self._client is None:
                self._client = self._dial()
            reply = self._client.request(command, timeout=opts.timeout)
            if isinstance(reply, str) and reply.lower().startswith("error"):
                raise UnrealCVCommandError(
                    f"{BACKEND} backend at {self.host}:{self.port}: {command!r} -> {reply!r}"
                )
            return parse(reply)

        return with_retries(
            try_once,
            opts,
            what=command,
            fatal=UnrealCVCommandError,
            # OSError covers ConnectionError, refused dials and socket timeouts.
            retry_on=(TimeoutError, OSError, _ReplyError, ImageDecodeError),
            drop=self.drop,
            failures=self.failures,
            error=lambda last: self._error(
                f"{command!r} failed {opts.attempts} time(s) (timeout {opts.timeout:g} s each); "
                f"last: {last}"
            ),
        )

    def close(self) -> None:
        self.drop()


def _parse_floats(count: int) -> Callable[[Any], np.ndarray]:
    def parse(reply: Any) -> np.ndarray:
        try:
            values = np.array([float(v) for v in str(reply).split()], dtype=np.float64)
        except ValueError:
            raise _ReplyError(f"expected {count} numbers, got {str(reply)[:80]!r}") from None
        if values.shape != (count,) or not np.all(np.isfinite(values)):
            raise _ReplyError(f"expected {count} numbers, got {str(reply)[:80]!r}")
        return values

    return parse


def _parse_ok(reply: Any) -> None:
    if not (isinstance(reply, str) and reply.strip().lower().startswith("ok")):
        raise _ReplyError(f"expected 'ok', got {str(reply)[:80]!r}")


def _parse_color(reply: Any) -> tuple[int, int, int]:
    try:
        return parse_unreal_color(reply)
    except ValueError as exc:
        raise _ReplyError(str(exc)) from None


def _fmt(values: Any) -> str:
    """Numbers for a command: fixed-point (Unreal's parser takes no exponents)."""
    return " ".join(f"{float(v):.10f}" for v in values)


def check_binary(binary: str) -> None:
    """Refuse (ConfigError naming it) a ``binary`` that is missing, not a file or not
    executable: checked before anything is written or launched."""
    if not os.path.isfile(binary):
        raise ConfigError(f"UnrealCVOptions.env_bin {binary!r} does not exist or is not a file")
    if not os.access(binary, os.X_OK):
        raise ConfigError(f"UnrealCVOptions.env_bin {binary!r} is not executable (chmod +x)")


def write_unrealcv_ini(binary: str, port: int, width: int, height: int) -> str:
    """Write ``unrealcv.ini`` beside ``binary`` (port and window size) and return its path.

    The file is never written through a symbolic link (refused with a ConfigError), so a
    settings file cannot aim the write at a file elsewhere."""
    path = os.path.join(os.path.dirname(os.path.abspath(binary)), "unrealcv.ini")
    flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0)
    if os.path.islink(path):
        raise ConfigError(f"{path!r} is a symbolic link; refusing to write unrealcv.ini there")
    try:
        fd = os.open(path, flags, 0o644)
    except OSError as exc:
        raise ConfigError(f"cannot write {path!r} beside UnrealCVOptions.env_bin: {exc}") from None
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(f"[UnrealCV.Core]\nPort={port}\nWidth={width}\nHeight={height}\n")
    return path


class UnrealCVBackend(Backend):
    """MAVs as UnrealCV cameras of one or more Unreal Engine instances (one port per env).

    Args:
        camera: the observation's resolution; engine images are centre-cropped to its aspect
            ratio and area-averaged to its size (:func:`~safeland.backends.images.fit_to_camera`).
        num_envs: number of MAVs; ``options.port`` must list one port per env when above 1.
        options: connection, camera id, safe objects, tolerances, optional launch.
    """

    name = BACKEND

    def __init__(self, camera: CameraConfig, num_envs: int, options: UnrealCVOptions):
        self.camera = camera
        self.num_envs = int(num_envs)
        self.options = options
        ports = options.ports
        if len(ports) != self.num_envs:
            raise ConfigError(
                f"UnrealCVOptions.port must list one port per env ({self.num_envs}), got "
                f"{options.port!r}"
            )
        self._process: subprocess.Popen | None = None
        frame = max_frame_bytes(camera, options)
        self.connections = [UnrealCVConnection(options.host, p, options, frame) for p in ports]
        try:
            if options.env_bin:
                self._launch()
            self.safe_colors = [
                [self.connections[i].request(f"vget /object/{name}/color", _parse_color)
                 for name in options.safe_objects]
                for i in range(self.num_envs)
            ]  # fmt: skip
            self._position = np.stack([self._location(i) for i in range(self.num_envs)])
        except BaseException:
            self.close()
            raise
        self._yaw = np.zeros(self.num_envs, dtype=np.float64)

    # -- engine process ------------------------------------------------------------------
    def _launch(self) -> None:
        opts = self.options
        if self.num_envs != 1:
            raise ConfigError("UnrealCVOptions.env_bin launches one engine: use num_envs=1")
        check_binary(opts.env_bin)
        width, height = opts.resolution
        write_unrealcv_ini(opts.env_bin, opts.ports[0], width, height)
        argv = [opts.env_bin] + ([opts.env_map] if opts.env_map else [])
        argv += [f"-ResX={width}", f"-ResY={height}", *opts.launch_args]
        self._process = subprocess.Popen(argv)
        deadline = time.monotonic() + opts.launch_wait
        while True:
            try:
                with socket.create_connection((opts.host, opts.ports[0]), timeout=1.0):
                    return
            except OSError:
                if self._process.poll() is not None:
                    raise BackendConnectionError(
                        BACKEND, opts.host, opts.ports[0],
                        f"{opts.env_bin} exited with code {self._process.returncode}",
                    ) from None  # fmt: skip
                if time.monotonic() > deadline:
                    raise BackendConnectionError(
                        BACKEND, opts.host, opts.ports[0],
                        f"{opts.env_bin} did not open the port within {opts.launch_wait:g} s",
                    ) from None  # fmt: skip
                time.sleep(0.2)

    # -- commands ------------------------------------------------------------------------
    def _location(self, i: int) -> np.ndarray:
        cam = self.options.cam_id
        loc = self.connections[i].request(f"vget /camera/{cam}/location", _parse_floats(3))
        return unreal_to_world_location(loc)

    def set_poses(self, index: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> None:
        cam = self.options.cam_id
        for j, i in enumerate(np.asarray(index, dtype=np.int64).reshape(-1)):
            loc = world_to_unreal_location(position[j])
            rot = world_yaw_to_unreal_rotation(float(yaw[j]))
            self.connections[i].request(f"vset /camera/{cam}/pose {_fmt([*loc, *rot])}", _parse_ok)
            self._position[i] = self._location(i)
            self._yaw[i] = float(yaw[j])

    def move(self, delta: np.ndarray) -> np.ndarray:
        cam = self.options.cam_id
        collided = np.zeros(self.num_envs, dtype=bool)
        for i in range(self.num_envs):
            target = self._position[i] + delta[i]
            self.connections[i].request(
                f"vset /camera/{cam}/moveto {_fmt(world_to_unreal_location(target))}", _parse_ok
            )
            self._position[i] = self._location(i)
            miss = float(np.linalg.norm(self._position[i] - target))
            collided[i] = miss > self.options.collision_tolerance
        return collided

    def fly(
        self,
        delta: np.ndarray,
        yaw: np.ndarray,
        setpoint: np.ndarray,
        duration: float,
        wind: np.ndarray | None = None,
    ) -> np.ndarray:
        """The continuous task's control period: the pose safeland's dynamics integrated
        (the wind's drift included), sent as ``moveto`` (swept, a stop short of it a
        collision, as :meth:`move`) and then the new heading as ``vset
        /camera/{cam}/rotation`` (pitch -90: the gimbal keeps the camera straight down).
        ``setpoint``, ``duration`` and ``wind`` are not needed."""
        collided = self.move(delta)
        cam = self.options.cam_id
        for i in range(self.num_envs):
            rot = world_yaw_to_unreal_rotation(float(yaw[i]))
            self.connections[i].request(f"vset /camera/{cam}/rotation {_fmt(rot)}", _parse_ok)
            self._yaw[i] = float(yaw[i])
        return collided

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        return self._position, self._yaw

    def render(self, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        cam, opts = self.options.cam_id, self.options
        w, h = self.camera.width, self.camera.height
        envs = range(self.num_envs) if index is None else np.asarray(index).reshape(-1)
        images = np.empty((len(envs), 3, h, w), dtype=np.uint8)
        safe = np.empty((len(envs), h, w), dtype=np.float32)
        pixels = self.connections[0].max_frame // 4 if self.connections else None

        def decode(data: bytes) -> np.ndarray:
            return decode_png(data, pixels)  # a frame's worth of RGBA pixels at most

        for j, i in enumerate(envs):
            conn = self.connections[i]
            lit = conn.request(f"vget /camera/{cam}/lit png", decode)
            mask = conn.request(f"vget /camera/{cam}/object_mask png", decode)
            rgb = fit_to_camera(lit, w, h)
            images[j] = np.clip(np.rint(rgb), 0, 255).astype(np.uint8).transpose(2, 0, 1)
            is_safe = color_mask(mask, self.safe_colors[i], opts.color_tolerance)
            safe[j] = np.clip(fit_to_camera(is_safe.astype(np.float32), w, h), 0.0, 1.0)
        return images, safe

    def close(self) -> None:
        for conn in getattr(self, "connections", []):
            conn.close()
        if self._process is not None and self._process.poll() is None:
            self._process.terminate()
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait(timeout=10)
        self._process = None


def create(config: EnvConfig, num_envs: int, options: UnrealCVOptions | None = None,
           **fields: Any) -> UnrealCVBackend:  # fmt: skip
    """An :class:`UnrealCVBackend` from ``options`` and/or :class:`UnrealCVOptions` fields."""
    opts = backend_options("unrealcv", options, **fields)
    return UnrealCVBackend(config.camera, num_envs, opts)
