"""Agents on real orthophotos: the shipped scenes of NEON imagery, each with its safe mask.

    python benchmarks/bench_real_scenes.py --out runs/real
        [--agents explicit-lsd just-land ...] [--scenes benchmarks/real_scenes]
        [--episodes 50] [--seed 0] [--stochastic] [--patience STEPS|off]
        [--env SECTION__FIELD=VALUE ...]

Every agent flies ``--episodes`` episodes of every scene file in ``--scenes`` (default: the
eleven of ``benchmarks/real_scenes``, 10 cm ground sampling, see its ``SOURCE.md``), as
``safeland evaluate --agent A --scene FILE`` does: the same episode seeds for every agent,
each scene fenced off at the thesis's +-15 m walls. No model was trained on these images,
so they measure transfer from the procedural families to real ground. Printed (and written
to ``OUT/real_scenes.md``): the successes per scene, the pooled rate with its 95 % interval,
and the other outcomes.

The default agents are the references and the shipped models: explicit-lsd on the true
mask, just-land, the pixel policy ``fast-scenes-64.zip``, the planner on the shipped
detector (``explicit-learned:segmenter-scenes-64.pt``) and the shipped policies
``segmenter-copy-ppo-64.zip`` and ``segmenter-copy-64.zip``. Each evaluation is written to
``OUT/AGENT/SCENE`` and reused by a later run with the same episodes, seed, action mode,
patience and env config (``--env``) and the same model file (its SHA-256), so an
interrupted run resumes where it stopped.
``--patience STEPS`` flies every agent with its patience bounded (``safeland evaluate
--patience``): after STEPS steps without descending it descends every step; ``--patience
off`` flies every agent unbounded. Without it each agent flies as built (the planners with
their own 60, the shipped policy with the 60 its record deploys it with), and a row names a
deployed bound.
"""

from __future__ import annotations

import argparse
import sys
from importlib.resources import files
from pathlib import Path

from safeland.agents import EXPLICIT_LEARNED, planned_safe_level
from safeland.cli._assignments import parse_env_overrides
from safeland.cli._evaluation_args import agent_specs, patience_setting
from safeland.config import NO_PATIENCE, ConfigError, EnvConfig, EvaluationConfig
from safeland.evaluation.compare import agent_labels
from safeland.evaluation.results import recorded_summary
from safeland.evaluation.stats import rate_text
from safeland.progress import log_line as _log
from safeland.sim.scenes.files import DESCRIPTOR_SUFFIXES

SCENES = Path(__file__).resolve().parent / "real_scenes"
_DATA = files("safeland") / "data"
AGENTS = (
    "explicit-lsd",
    "just-land",
    str(_DATA / "fast-scenes-64.zip"),
    f"explicit-learned:{_DATA / 'segmenter-scenes-64.pt'}",
    str(_DATA / "segmenter-copy-ppo-64.zip"),
    str(_DATA / "segmenter-copy-64.zip"),
)
OUTCOMES = ("collision", "unsafe-landing", "timeout")


def scene_files(folder: Path, flag: str = "--scenes") -> list[Path]:
    """The scene descriptors (``*.json``, ``*.yaml``, ``*.yml``) of ``folder``, by name; none
    is an error naming ``flag``, the option that gave the folder."""
    found = sorted(p for p in folder.iterdir() if p.suffix in DESCRIPTOR_SUFFIXES)
    if not found:
        raise ConfigError(
            f"{flag}: no scene file ({', '.join(DESCRIPTOR_SUFFIXES)}) in {str(folder)!r}"
        )
    return found


def agent_name(spec: str) -> str:
    """A short name of an agent spec: a model file's stem (``explicit-learned-`` before a
    segmenter's), else the spec."""
    if spec.startswith(EXPLICIT_LEARNED):
        return "explicit-learned-" + Path(spec.removeprefix(EXPLICIT_LEARNED)).stem
    return Path(spec).stem if spec.endswith(".zip") else spec


def evaluation_summary(agent: str, scene: Path, out: Path, args, config: EnvConfig) -> dict:
    """The summary of ``agent`` on ``scene``: reused from ``out`` when it was flown with the
    same model file, episodes, env config and, for a planner, safe level, or flown and
    written there."""
    from safeland.agents import make_agent, with_patience
    from safeland.evaluation import evaluate
    from safeland.evaluation.results import write_result
    from safeland.evaluation.runner import flown_config

    deterministic = not args.stochastic
    cfg = config.replace(scene__name=str(scene))
    ev = EvaluationConfig(episodes=args.episodes, seed=args.seed, deterministic=deterministic,
                          patience=args.patience)  # fmt: skip
    built = make_agent(agent, cfg)
    flown = flown_config(with_patience(built, ev.patience), cfg, ev)
    summary = recorded_summary(out, agent, cfg.scene.name, args.episodes, args.seed,
                               deterministic, args.patience, flown,
                               planned_safe_level(agent))  # fmt: skip
    if summary is None:
        result = evaluate(built, cfg, ev, progress=False)
        write_result(result, out, overwrite=True)
        summary = result.summary()
    return summary


def agent_row(label: str, summaries: list[dict]) -> str:
    """One markdown row: successes per scene, pooled, and the failures by kind."""
    wins = sum(s["successes"] for s in summaries)
    n = sum(s["episodes"] for s in summaries)
    fails = [sum(s["outcomes"].get(o, 0) for s in summaries) for o in OUTCOMES]
    cells = [str(s["successes"]) for s in summaries]
    return "| " + " | ".join([label, *cells, rate_text(wins, n), *map(str, fails)]) + " |"


def table(scenes: list[Path], rows: list[tuple[str, list[dict]]], episodes: int,
          patience: int | str | None = None) -> str:  # fmt: skip
    head = ["agent", *(p.stem for p in scenes), "pooled", *OUTCOMES]
    bound = {None: "", NO_PATIENCE: ", every agent's patience unbounded"}.get(
        patience, f", every agent's patience bounded at {patience} steps"
    )
    lines = [f"Successes of {episodes} episodes per scene{bound}.", "",
             "| " + " | ".join(head) + " |", "|---" + "|---:" * (len(head) - 1) + "|"]  # fmt: skip
    lines += [agent_row(label, summaries) for label, summaries in rows]
    return "\n".join(lines) + "\n"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="folder of the evaluations")
    ap.add_argument("--agents", nargs="+", default=list(AGENTS), metavar="AGENT",
                    help="agent specs, as safeland evaluate --agent takes them, space- or "
                         "comma-separated (default: the references and the shipped "
                         "models)")  # fmt: skip
    ap.add_argument("--scenes", type=Path, default=SCENES, help="folder of scene files")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0, help="evaluation seed (default 0)")
    ap.add_argument("--stochastic", action="store_true", help="sample trained policies")
    ap.add_argument("--patience", type=patience_setting(), default=None,
                    metavar="STEPS|off", help="bound every agent's patience at STEPS steps without "
                    "descending, or off: unbounded (default: each agent as built)")  # fmt: skip
    ap.add_argument("--env", action="append", default=[], metavar="SECTION__FIELD=VALUE",
                    help="env config field for every evaluation (repeatable)")  # fmt: skip
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error(f"--episodes must be >= 1, got {args.episodes}")
    if not args.scenes.is_dir():
        ap.error(f"--scenes: {str(args.scenes)!r} is not a folder")
    return args


def main(argv: list[str] | None = None) -> str:
    args = parse_args(argv)
    config = EnvConfig().replace(**parse_env_overrides(args.env))
    scenes = scene_files(args.scenes)
    agents = agent_specs(args.agents)
    from safeland.agents import make_agent, with_patience

    for agent in agents:  # every spec checked before the first episode flies
        with_patience(make_agent(agent, config), args.patience)
    labels = agent_labels([agent_name(a) for a in agents])
    rows = []
    total, done = len(agents) * len(scenes), 0
    for agent, label in zip(agents, labels, strict=True):
        summaries = []
        for scene in scenes:
            summaries.append(evaluation_summary(agent, scene, args.out / label / scene.stem,
                                                args, config))  # fmt: skip
            done += 1
            _log(f"{done}/{total} {label} on {scene.stem}: {summaries[-1]['successes']}"
                 f"/{summaries[-1]['episodes']}")  # fmt: skip
        deployed = summaries[0].get("patience") if args.patience is None else None
        rows.append((label if deployed is None else f"{label} (patience {deployed})", summaries))
    text = table(scenes, rows, args.episodes, args.patience)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "real_scenes.md").write_text(text)
    print(text, end="")
    return text


if __name__ == "__main__":
    try:
        main()
    except (ConfigError, ValueError, FileNotFoundError) as exc:
        print(f"bench_real_scenes: {exc}", file=sys.stderr)
        sys.exit(2)
