"""How far could a detector blind to relief go? explicit-lsd on each view's semantic mask.

    python benchmarks/diagnose_ceiling.py [--families meadow,glacier] [--seeds 1000-1049]
        [--episodes 50] [--seed 0] [--scene-store DIR]

A learned detector sees the image; on the families' flat-drawn floor the relief only shades
the texture, so the slope and roughness criterion (thesis 1.2, Forster et al.) is a hazard it
can hardly see. This flies explicit-lsd, planning on each view's *semantic* safe mask (the
family's hazards, with the elevation criterion off: the same texture bit for bit,
:data:`~diagnose_slopes.NO_CRITERION`), on the same episodes as ``safeland evaluate
--agent explicit-lsd --scene FAMILY:SEEDS --episodes N --seed S``, and scores each touchdown
on the true mask: the landable fraction of the view at the touchdown pose (thesis rule:
> ``TaskConfig.success_threshold``), rendered on the true scene. Collisions and timeouts are
the same in both scenes (they share the walls). Printed per family and pooled, with Wilson
intervals: explicit-lsd on the true mask, and on the semantic mask scored on the truth (a
detector that knew every semantic hazard and no relief).

The touchdown pose is the episode's last recorded state; rendering the semantic scene there
is checked against the landable fraction the env reported (printed as the pose check).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
from pathlib import Path

import numpy as np

from safeland.agents.explicit_lsd import ExplicitLSDAgent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation.runner import evaluate
from safeland.evaluation.stats import wilson_interval
from safeland.sim.camera import clear_beyond_walls, landable_fraction, render
from safeland.sim.motion import flight_area
from safeland.sim.scenes import FAMILIES
from safeland.sim.scenes.make import SceneCollection
from safeland.sim.scenes.store import use_scene_store

_spec = importlib.util.spec_from_file_location(
    "diagnose_slopes", Path(__file__).with_name("diagnose_slopes.py")
)
_slopes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_slopes)
NO_CRITERION = _slopes.NO_CRITERION


def landable_at(scene, config: EnvConfig, x: float, y: float, z: float, yaw: float) -> float:
    """The landable fraction the env scores a touchdown with, at that pose on ``scene``."""
    position = np.array([[x, y, z]], dtype=np.float64)
    yaws = np.array([yaw], dtype=np.float64)
    _, safe = render(scene, position, yaws, config.camera)
    walls = flight_area(config.motion, scene.walls)[None, :]
    clear_beyond_walls(safe, position, yaws, config.camera, walls)
    return float(landable_fraction(safe)[0])


@dataclasses.dataclass
class FamilyCeiling:
    family: str
    episodes: int
    true_mask: int
    """explicit-lsd's successes on the true mask."""
    semantic: int
    """explicit-lsd on the semantic mask, its touchdowns scored on the true mask."""
    worst_check: float
    """The largest difference between the rescored and the env's landable fraction on the
    semantic scene (the pose reconstruction's check)."""


def family_ceiling(family: str, seeds: str, evaluation: EvaluationConfig) -> FamilyCeiling:
    scenes = f"{family}:{seeds}"
    truth = EnvConfig().replace(scene__name=scenes)
    blind = truth.replace(scene__max_slope_deg=NO_CRITERION.max_slope_deg,
                          scene__max_roughness=NO_CRITERION.max_roughness)  # fmt: skip
    true_run = evaluate(ExplicitLSDAgent(truth.camera, truth.motion), truth, evaluation,
                        progress=False)  # fmt: skip
    blind_run = evaluate(ExplicitLSDAgent(blind.camera, blind.motion), blind, evaluation,
                         progress=False)  # fmt: skip
    true_scenes = SceneCollection(scenes, truth.scene)
    blind_scenes = SceneCollection(scenes, blind.scene)
    names = list(true_scenes.names)
    threshold = truth.task.success_threshold
    successes, worst = 0, 0.0
    for k, outcome in enumerate(blind_run.episodes["outcome"]):
        if outcome not in ("success", "unsafe-landing"):
            continue  # collisions and timeouts do not depend on the mask
        last = {f: v[-1] for f, v in blind_run.trajectory(k).items()}  # the touchdown pose
        pose = (last["x"], last["y"], last["z"], last["yaw"])
        index = names.index(str(blind_run.episodes["scene"][k]))
        check = landable_at(blind_scenes[index], blind, *pose)
        worst = max(worst, abs(check - float(last["landable_fraction"])))
        successes += landable_at(true_scenes[index], truth, *pose) > threshold
    true_successes = int(np.sum(true_run.episodes["outcome"] == "success"))
    return FamilyCeiling(family, blind_run.num_episodes, true_successes, successes, worst)


def _cell(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} = {k / n:.0%} [{lo:.0%}, {hi:.0%}]"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--families", default=",".join(FAMILIES))
    p.add_argument("--seeds", default="1000-1049", help="scene seeds of each family")
    p.add_argument("--episodes", type=int, default=50, help="episodes per family")
    p.add_argument("--seed", type=int, default=0, help="evaluation seed")
    p.add_argument("--scene-store", default=None, metavar="DIR")
    args = p.parse_args(argv)
    families = [f for f in args.families.split(",") if f]
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        p.error(f"--families: unknown {unknown}; choose from {', '.join(FAMILIES)}")
    evaluation = EvaluationConfig(episodes=args.episodes, seed=args.seed,
                                  num_envs=min(args.episodes, 50))  # fmt: skip
    rows = []
    with use_scene_store(args.scene_store):
        for family in families:
            rows.append(family_ceiling(family, args.seeds, evaluation))
            r = rows[-1]
            print(f"{family}: true mask {r.true_mask}/{r.episodes}, semantic mask only "
                  f"{r.semantic}/{r.episodes} (pose check {r.worst_check:.1e})",
                  flush=True)  # fmt: skip
    n = sum(r.episodes for r in rows)
    print()
    print("| | " + " | ".join(r.family for r in rows) + " | pooled |")
    print("|---|" + "---:|" * len(rows) + "---|")
    labels = (("explicit-lsd, true mask", "true_mask"),
              ("explicit-lsd, semantic mask only (relief unseen)", "semantic"))  # fmt: skip
    for label, key in labels:
        cells = " | ".join(str(getattr(r, key)) for r in rows)
        print(f"| {label} | {cells} | {_cell(sum(getattr(r, key) for r in rows), n)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
