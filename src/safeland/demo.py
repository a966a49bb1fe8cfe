"""``make demo``: fly the built-in checkerboard task and show where the results are.

Runs one JustLand episode with a camera-and-map image strip and an animated GIF, so a fresh
checkout shows the simulator working in seconds; then evaluates the four baselines on the same
50 evaluation episodes of the checkerboard (batched), writes their comparison table and
figures, and checks JustLand's measured success rate against the scene's geometry. When
Stable-Baselines3 is installed, a trained PPO policy (``fast`` preset) lands beside them: the
one shipped in ``safeland/data/``, or, with ``--train``, one trained here first.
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


SHIPPED_MODEL = Path(__file__).parent / "data" / "fast-checkerboard-64.zip"
"""A ``fast``-preset policy trained on the checkerboard (provenance in the ``.json`` beside)."""


def policy_for_demo(out: Path, train: bool) -> Path | None:
    """The PPO model the demo evaluates: trained into ``out`` with ``train``, else shipped.

    None when Stable-Baselines3 is not installed (the demo then shows the baselines only).
    """
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("Stable-Baselines3 not installed: pip install 'safeland[sb3]' to see PPO land")
        return None
    if not train:
        return SHIPPED_MODEL
    from safeland.train import train as train_run
    from safeland.train import train_preset

    if (out / "model.zip").is_file():
        print(f"reusing the policy trained earlier: {out / 'model.zip'}")
        return out / "model.zip"
    result = train_run(train_preset("fast"), out, seed=0, resume=(out / "run.json").exists())
    print(
        f"trained {result.num_timesteps:,} steps in {result.wall_s:.0f} s "
        f"({result.steps_per_s:,.0f} steps/s): {result.model_path}"
    )
    return result.model_path


def run_baselines(
    out: Path, episodes: int = 50, seed: int = 0, policy: Path | None = None
) -> list[Path]:
    """The four baselines (and ``policy``, a saved SB3 model) on the same evaluation episodes;
    the table, figures and a GIF."""
    from safeland.agents import make_agent
    from safeland.config import EnvConfig, EvaluationConfig
    from safeland.evaluation import compare
    from safeland.evaluation.geometry import just_land_success_rate
    from safeland.evaluation.results import markdown_table, read_result
    from safeland.plots import episode_video, plot_directory
    from safeland.sim.scenes.make import make_scene

    cfg = EnvConfig()
    names = ("random", "random-down", "just-land", "explicit-lsd")
    agents = [make_agent(n, cfg) for n in names]
    if policy is not None:
        agents.append(make_agent(policy, cfg))
    results, tables = compare(
        agents,
        out,
        cfg,
        EvaluationConfig(episodes=episodes, seed=seed),
        overwrite=True,
    )
    print(markdown_table([r.summary() for r in results]), end="")
    seconds = sum(r.elapsed_s for r in results)
    print(f"{len(agents)} agents x {episodes} episodes in {seconds:.1f} s")
    rate, se = just_land_success_rate(cfg, make_scene(cfg.scene))
    just = results[names.index("just-land")].summary()
    lo, hi = just["ci95"]
    inside = "inside" if lo <= rate <= hi else "OUTSIDE"
    print(
        f"just-land from scene geometry: {rate:.3f} +- {se:.3f}; measured "
        f"{just['success_rate']:.2f} [{lo:.2f}, {hi:.2f}]: {inside} the interval"
    )
    plot_directory(out, video=False)
    video = episode_video(
        read_result(out / "explicit-lsd"), 0, out / "explicit-lsd" / "figures" / "episode.gif"
    )
    return [tables[0], out / "figures" / "success.png", out / "<agent>" / "figures", video]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("runs/demo"),
        help="directory for the demo's files (created if missing)",
    )
    parser.add_argument(
        "--episodes", type=int, default=50, help="evaluation episodes per baseline (default 50)"
    )
    parser.add_argument(
        "--train",
        action="store_true",
        help="train a fast-preset PPO policy first (about 5 minutes on 2 cores) instead of "
        "evaluating the shipped one",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    result = run_episode_strip(args.out)
    print(
        f"JustLand episode: {result['outcome']} after {result['steps']} steps, "
        f"l = {result['landable_fraction']:.2f}"
    )
    print(f"episode strip: {args.out / 'episode_strip.png'}")
    print(f"episode video: {args.out / 'episode.gif'}")
    policy = policy_for_demo(args.out / "train", args.train)
    table, bars, per_agent, video = run_baselines(
        args.out / "baselines", episodes=args.episodes, policy=policy
    )
    print(f"baseline table: {table}")
    print(f"success bars with 95 % intervals: {bars}")
    print(f"reward surfaces, rewards per step: {per_agent}")
    print(f"explicit-lsd episode video: {video}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
