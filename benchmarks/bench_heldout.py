"""Train the ``fast`` preset on procedural scene families and evaluate it on held-out seeds of
those families and on a family left out of training, beside ``just-land`` and
``explicit-lsd``: the README's "trained policy on held-out scenes" table (issue 4).

Per training seed: ``--steps`` env steps of the ``fast`` preset on ``--train-scenes``, then
``--finetune-steps`` more from that model with the learning rate decaying linearly from 3e-4
to 0 and entropy 0.005 (``safeland train --init-from ... --hp lr_schedule=linear ...``).
Each model is evaluated, like ``safeland compare --episodes 50 --seed 0 --scene
FAMILY:1000-1049 --train-scenes ...``, on every family of ``--families``; the pooled line
counts the held-out seeds of the trained families only.

    PYTHONPATH=src python benchmarks/bench_heldout.py --seeds 0 --out runs/heldout
    PYTHONPATH=src python benchmarks/bench_heldout.py --models runs/gen-ft/model.zip  # eval only

A run directory that already holds a finished model is reused, not retrained, so an
interrupted benchmark continues where it stopped. About an hour per seed on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from safeland.agents import make_agent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate
from safeland.evaluation.stats import wilson_interval
from safeland.sim.scenes.spec import check_disjoint, parse_scene_set
from safeland.train.presets import train_preset
from safeland.train.run import train

TRAIN_SCENES = "meadow:0-79,urban:0-79,construction:0-79"
FAMILIES = ("meadow", "urban", "construction", "glacier")
FINETUNE = {"lr_schedule": "linear", "learning_rate": 3e-4, "ent_coef": 0.005}
BASELINES = ("just-land", "explicit-lsd")


def _steps(n: int) -> str:
    return f"{n / 1e6:.1f} M" if n >= 100_000 else f"{n:,}"


def _train_or_reuse(preset, out: Path, **kwargs) -> dict:
    """Train into ``out`` unless it already holds a finished model; the run's figures."""
    record_path = out / "run.json"
    if (out / "model.zip").is_file() and record_path.is_file():
        print(f"reusing {out / 'model.zip'}", file=sys.stderr, flush=True)
    else:
        print(f"training into {out} ...", file=sys.stderr, flush=True)
        train(preset, out, progress=True, **kwargs)
    record = json.loads(record_path.read_text())
    seg = record["segments"]
    return {
        "model": str(out / "model.zip"),
        "steps": record["finished"]["num_timesteps"],
        "wall_s": round(sum(s.get("wall_s", 0.0) for s in seg), 1),
        "steps_per_s": seg[-1].get("steps_per_s"),
    }


def _evaluate(agent_spec: str, family: str, args) -> dict:
    scene = f"{family}:{args.eval_scenes}"  # disjoint from training: checked once in main()
    summary = evaluate(
        make_agent(agent_spec),
        EnvConfig().replace(scene__name=scene, reward="fast"),
        EvaluationConfig(episodes=args.episodes, seed=args.eval_seed),
        progress=False,
    ).summary()
    outcomes = {k: v for k, v in summary["outcomes"].items() if v and k != "success"}
    return {"successes": summary["successes"], "episodes": args.episodes, "failures": outcomes}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="*", default=[0])
    parser.add_argument("--models", nargs="*", default=[], help="evaluate these instead")
    parser.add_argument("--out", type=Path, default=Path("runs/heldout"))
    parser.add_argument("--train-scenes", default=TRAIN_SCENES)
    parser.add_argument("--families", nargs="+", default=list(FAMILIES))
    parser.add_argument("--eval-scenes", default="1000-1049", help="seed range per family")
    parser.add_argument("--steps", type=int, default=5_000_000)
    parser.add_argument("--finetune-steps", type=int, default=2_500_000)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--eval-seed", type=int, default=0)
    parser.add_argument("--no-baselines", action="store_true")
    args = parser.parse_args(argv)
    trained = {name.split(":")[0] for name in parse_scene_set(args.train_scenes)}
    for family in args.families:
        # the held-out protocol (as --train-scenes), checked before any training
        check_disjoint(args.train_scenes, f"{family}:{args.eval_scenes}")

    models: list[tuple[str, dict]] = [(m, {"model": m}) for m in args.models]
    if not args.models:
        preset = train_preset("fast")
        config = EnvConfig().replace(scene__name=args.train_scenes)
        for seed in args.seeds:
            base = _train_or_reuse(preset, args.out / f"seed{seed}", seed=seed,
                                   total_steps=args.steps, config=config)  # fmt: skip
            tuned = _train_or_reuse(
                preset.replace(**FINETUNE),
                args.out / f"seed{seed}-ft",
                seed=seed,
                total_steps=args.finetune_steps,
                config=config,
                init_from=base["model"],
            )
            models.append((f"PPO fast seed {seed}, {_steps(base['steps'])} steps", base))
            models.append((f"PPO fast seed {seed}, + {_steps(tuned['steps'])} fine-tuning",
                           tuned))  # fmt: skip
    agents = [(label, info["model"]) for label, info in models]
    if not args.no_baselines:
        agents += [(b, b) for b in BASELINES]

    rows = []
    for label, spec in agents:
        row = {"agent": label, "families": {}}
        for family in args.families:
            row["families"][family] = _evaluate(spec, family, args)
            print(json.dumps({"agent": label, "family": family, **row["families"][family]}),
                  flush=True)  # fmt: skip
        rows.append(row)

    print(f"\nsuccesses of {args.episodes} (Wilson 95 %), scenes FAMILY:{args.eval_scenes}, "
          f"--seed {args.eval_seed}; trained on {args.train_scenes}")  # fmt: skip
    heads = [f"{f} ({'held-out seeds' if f in trained else 'left out'})" for f in args.families]
    print("| agent | " + " | ".join(heads) + " | pooled held-out seeds |")
    print("|---" * (len(heads) + 2) + "|")
    for row in rows:
        cells = []
        for family in args.families:
            k = row["families"][family]["successes"]
            lo, hi = wilson_interval(k, args.episodes)
            cells.append(f"{k} [{lo:.2f}, {hi:.2f}]")
        held = [row["families"][f]["successes"] for f in args.families if f in trained]
        n = args.episodes * len(held)
        pooled = sum(held)
        lo, hi = wilson_interval(pooled, n) if n else (0.0, 0.0)
        cells.append(f"{pooled}/{n} = {pooled / n:.0%} [{lo:.0%}, {hi:.0%}]" if n else "-")
        print(f"| {row['agent']} | " + " | ".join(cells) + " |")
    for label, info in models:
        if "steps" in info:
            print(f"{label}: {info['steps']:,} steps, {info['wall_s']:,.0f} s of training, "
                  f"{info['steps_per_s']:,.0f} steps/s in its last segment")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
