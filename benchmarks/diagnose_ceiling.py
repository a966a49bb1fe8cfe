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

With ``--segmenter FILE.pt``, a third row: ``explicit-learned`` on that detector with the
relief told, the other way round: the planner on the detector's predicted safe probability
of each cell, capped by the share of the cell the elevation criterion allows (rendered from
a scene whose mask is the criterion alone), scored on the true mask the same way. What the
detector's semantics alone cost, were the relief measured perfectly (a depth sensor).

The touchdown pose is the episode's last recorded state; rendering the scene flown there is
checked against the landable fraction the env reported (printed as the pose check).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
from pathlib import Path

import numpy as np

from safeland.agents.explicit_learned import ExplicitLearnedAgent
from safeland.agents.explicit_lsd import ExplicitLSDAgent
from safeland.backends.builtin import BuiltinBackend
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation.runner import evaluate
from safeland.evaluation.stats import rate_text
from safeland.sim.camera import clear_beyond_walls, landable_fraction, render
from safeland.sim.motion import flight_area
from safeland.sim.scene import Scene
from safeland.sim.scenes import FAMILIES
from safeland.sim.scenes.make import SceneCollection
from safeland.sim.scenes.store import use_scene_store
from safeland.train.segmenter import cell_targets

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


class ReliefToldAgent(ExplicitLearnedAgent):
    """explicit-learned whose predicted safe probability of each 4 x 4-pixel cell is capped
    by the share of the cell the elevation criterion allows (the observed ``safe_mask`` of a
    scene whose mask is that criterion alone)."""

    name = "explicit-learned-relief-told"
    needs_safe_mask = True

    def predicted_safe(self, observation) -> np.ndarray:
        allowed = cell_targets(np.asarray(observation["safe_mask"], dtype=np.float32))
        return np.minimum(super().predicted_safe(observation), allowed)


def relief_allowed(true: Scene, semantic: Scene) -> Scene:
    """``true`` with the mask of its elevation criterion alone: safe wherever the criterion
    allows the ground (the true mask, or ground the semantics forbid)."""
    return Scene(texture=true.texture, safe=true.safe | ~semantic.safe, extent=true.extent,
                 name=true.name, elevation=true.elevation, walls=true.walls)  # fmt: skip


def rescored(run, flown, truth_scenes, config: EnvConfig) -> tuple[int, float]:
    """Touchdowns of ``run`` (flown over the scenes ``flown``, in the order of
    ``truth_scenes``' names) that succeed on the true mask, and the pose check: the largest
    difference between the view rendered on the flown scene at the last recorded pose and
    the landable fraction the env reported there."""
    names = list(truth_scenes.names)
    threshold = config.task.success_threshold
    successes, worst = 0, 0.0
    for k, outcome in enumerate(run.episodes["outcome"]):
        if outcome not in ("success", "unsafe-landing"):
            continue  # collisions and timeouts do not depend on the mask
        last = {f: v[-1] for f, v in run.trajectory(k).items()}  # the touchdown pose
        pose = (last["x"], last["y"], last["z"], last["yaw"])
        index = names.index(str(run.episodes["scene"][k]))
        check = landable_at(flown[index], config, *pose)
        worst = max(worst, abs(check - float(last["landable_fraction"])))
        successes += landable_at(truth_scenes[index], config, *pose) > threshold
    return successes, worst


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
    scenes flown (the pose reconstruction's check)."""
    relief_told: int | None = None
    """explicit-learned with the relief told (``--segmenter``), scored on the true mask."""


def family_ceiling(
    family: str, seeds: str, evaluation: EvaluationConfig, segmenter: str | None = None
) -> FamilyCeiling:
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
    semantic, worst = rescored(blind_run, blind_scenes, true_scenes, truth)
    told = None
    if segmenter is not None:
        allowed = [relief_allowed(true_scenes[i], blind_scenes[i]) for i in range(len(true_scenes))]
        backend = BuiltinBackend(allowed, truth.camera, truth.motion, evaluation.num_envs)
        agent = ReliefToldAgent(segmenter, truth.camera, truth.motion)
        told_run = evaluate(agent, truth, evaluation, progress=False, backend=backend)
        if list(told_run.episodes["scene"]) != list(true_run.episodes["scene"]):
            raise RuntimeError(f"{family}: the relief-told run flew other scenes")
        told, check = rescored(told_run, allowed, true_scenes, truth)
        worst = max(worst, check)
    true_successes = int(np.sum(true_run.episodes["outcome"] == "success"))
    return FamilyCeiling(family, blind_run.num_episodes, true_successes, semantic, worst, told)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--families", default=",".join(FAMILIES))
    p.add_argument("--seeds", default="1000-1049", help="scene seeds of each family")
    p.add_argument("--episodes", type=int, default=50, help="episodes per family")
    p.add_argument("--seed", type=int, default=0, help="evaluation seed")
    p.add_argument("--scene-store", default=None, metavar="DIR")
    p.add_argument(
        "--segmenter",
        default=None,
        metavar="FILE.pt",
        help="also fly explicit-learned on this detector with the relief told",
    )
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
            rows.append(family_ceiling(family, args.seeds, evaluation, args.segmenter))
            r = rows[-1]
            told = "" if r.relief_told is None else f", relief told {r.relief_told}/{r.episodes}"
            print(f"{family}: true mask {r.true_mask}/{r.episodes}, semantic mask only "
                  f"{r.semantic}/{r.episodes}{told} (pose check {r.worst_check:.1e})",
                  flush=True)  # fmt: skip
    n = sum(r.episodes for r in rows)
    print()
    print("| | " + " | ".join(r.family for r in rows) + " | pooled |")
    print("|---|" + "---:|" * len(rows) + "---|")
    labels = [("explicit-lsd, true mask", "true_mask"),
              ("explicit-lsd, semantic mask only (relief unseen)", "semantic")]  # fmt: skip
    if args.segmenter is not None:
        labels.append((f"explicit-learned on {Path(args.segmenter).name}, relief told",
                       "relief_told"))  # fmt: skip
    for label, key in labels:
        cells = " | ".join(str(getattr(r, key)) for r in rows)
        print(f"| {label} | {cells} | {rate_text(sum(getattr(r, key) for r in rows), n)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
