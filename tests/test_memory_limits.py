"""The limit cases under a 4 GB address-space limit (``resource.setrlimit(RLIMIT_AS)``): each
is refused with one line naming its limit, not a MemoryError, and an input at the camera
limit runs within it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

resource = pytest.importorskip("resource")

LIMIT = 4 << 30
SRC = str(Path(__file__).resolve().parents[1] / "src")

SCRIPT = r"""
import contextlib, io, json, resource, socket, struct, sys
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
sys.path[:0] = [{src!r}, {tests!r}]
from test_bad_inputs import huge_png
from safeland.cli import main

tmp = __import__("pathlib").Path({tmp!r})
site = tmp / "site.json"
site.write_text(json.dumps({{"image": str(huge_png(tmp / "big.png", 12000, 12000)),
                             "safe_mask": "big.png", "metres": [100, 100]}}))
quick = ["--episodes", "1", "--num-envs", "1", "--no-progress", "--out", str(tmp / "out")]
cases = {{
    "camera-huge": ["--env", "camera__width=100000", "--env", "camera__height=100000"],
    "camera-wide": ["--env", "camera__width=100000"],
    "scene-set": ["--scene", "urban:0-99999999"],
    "image-bomb": ["--scene", str(site)],
    "batch": ["--env", "camera__width=1000", "--env", "camera__height=1000",
              "--num-envs", "50", "--episodes", "50"],
    "texels": ["--env", "scene__size=100000"],
    "max-steps": ["--env", "task__max_steps=1000000000"],
    "recorded-steps": ["--episodes", "1000000", "--env", "task__max_steps=10000"],
}}
results = {{}}
for name, extra in cases.items():
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["evaluate", "--agent", "just-land", *quick, *extra])
    results[name] = [code, err.getvalue()]

err = io.StringIO()
with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
    code = main(["train", "--out", str(tmp / "run"), "--hp", "n_steps=1000000", "--no-progress"])
results["rollout"] = [code, err.getvalue()]

from safeland.backends.unrealcv import _FrameTooLarge, read_frame
a, b = socket.socketpair()
a.sendall(struct.pack("<II", 0x9E2B83C1, 4_000_000_000))
try:
    read_frame(b, 1 << 24)
    results["frame"] = [0, ""]
except _FrameTooLarge as exc:
    results["frame"] = [2, str(exc)]

import numpy as np
from safeland.config import EnvConfig
from safeland.envs.vector import LandingVectorEnv
env = LandingVectorEnv(1, config=EnvConfig().replace(camera__width=1024, camera__height=1024))
env.reset(seed=0)
env.step(np.zeros(1, dtype=np.int64))
results["accepted-1024x1024"] = [0, ""]
results["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(results))
"""

NEEDLES = {
    "camera-huge": "max_pixels",
    "camera-wide": "max_pixels",
    "scene-set": "max_scenes",
    "image-bomb": "max_image_pixels",
    "batch": "max_batch_pixels",
    "texels": "max_image_pixels",
    "frame": "4000000000 bytes",
    "max-steps": "TaskConfig.max_steps",
    "recorded-steps": "MAX_RECORDED_STEPS",
    "rollout": "MAX_ROLLOUT_BYTES",
}


def test_limit_cases_fail_clearly_under_a_4_gb_address_space(tmp_path):
    script = SCRIPT.format(
        limit=LIMIT, src=SRC, tests=str(Path(__file__).parent), tmp=str(tmp_path)
    )
    env = {"OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300, env=env
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    results = json.loads(proc.stdout.strip().splitlines()[-1])
    for name, needle in NEEDLES.items():
        code, err = results[name]
        assert code == 2, (name, err)
        assert needle in err and "MemoryError" not in err and "Traceback" not in err, err
        assert len(err.strip().splitlines()) == 1, err
    assert results["accepted-1024x1024"] == [0, ""]
    assert results["peak_rss_mb"] < LIMIT / 2**20
    assert "MemoryError" not in proc.stderr


@pytest.mark.slow
def test_the_largest_accepted_batch_runs_under_4_gb():
    script = (
        "import resource, sys\n"
        f"resource.setrlimit(resource.RLIMIT_AS, ({LIMIT}, {LIMIT}))\n"
        f"sys.path.insert(0, {SRC!r})\n"
        "import numpy as np\n"
        "from safeland.config import CameraConfig, EnvConfig\n"
        "from safeland.envs.vector import LandingVectorEnv\n"
        "n = CameraConfig().max_batch_pixels // (1024 * 1024)\n"
        "cfg = EnvConfig().replace(camera__width=1024, camera__height=1024)\n"
        "env = LandingVectorEnv(n, config=cfg)\n"
        "env.reset(seed=0)\n"
        "env.step(np.zeros(n, dtype=np.int64))\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024)\n"
    )
    env = {"OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=600, env=env
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert int(proc.stdout.split()[-1]) < LIMIT / 2**20
