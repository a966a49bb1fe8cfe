"""``make demo``: fly the built-in checkerboard task and show where the results are.

Runs one JustLand episode with a camera-and-map image strip and an animated GIF, so a fresh
checkout shows the simulator working in seconds.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from safeland.envs import LandingEnv
from safeland.sim.motion import DOWN_ACTION


def _upscale(image: np.ndarray, size: int) -> np.ndarray:
    k = max(1, size // image.shape[0])
    return np.repeat(np.repeat(image, k, axis=0), k, axis=1)


def run_episode_strip(out: Path, seed: int = 3, frames: int = 6) -> dict:
    """One JustLand episode: a PNG strip of camera view over map, and a GIF."""
    import imageio.v2 as imageio

    env = LandingEnv(render_mode="rgb_array")
    obs, _ = env.reset(seed=seed)
    views = [(np.transpose(obs["image"], (1, 2, 0)), env.render())]
    done, info = False, {}
    while not done:
        obs, _, terminated, truncated, info = env.step(DOWN_ACTION)
        done = terminated or truncated
        views.append((np.transpose(obs["image"], (1, 2, 0)), env.render()))
    tiles = [np.concatenate([_upscale(cam, 256), top], axis=0) for cam, top in views]
    pick = np.linspace(0, len(tiles) - 1, frames).round().astype(int)
    strip = np.concatenate([tiles[i] for i in pick], axis=1)
    out.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(out / "episode_strip.png", strip)
    imageio.mimsave(out / "episode.gif", tiles, duration=0.1, loop=0)
    return {
        "steps": int(info["steps"]),
        "outcome": info["outcome"],
        "landable_fraction": float(info["landable_fraction"]),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("runs/demo"),
        help="directory for the demo's files (created if missing)",
    )
    args = parser.parse_args(argv)
    result = run_episode_strip(args.out)
    print(
        f"JustLand episode: {result['outcome']} after {result['steps']} steps, "
        f"l = {result['landable_fraction']:.2f}"
    )
    print(f"episode strip: {args.out / 'episode_strip.png'}")
    print(f"episode video: {args.out / 'episode.gif'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
