"""Arguments shared by ``safeland evaluate`` and ``safeland compare``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from safeland.cli._assignments import parse_env_overrides
from safeland.config import (
    MAX_TEXT_FILE_BYTES,
    NO_PATIENCE,
    REWARD_PRESETS,
    ConfigError,
    EnvConfig,
    EvaluationConfig,
    load_json,
    read_user_text,
)
from safeland.evaluation.seeds import EVALUATION_SEED_OFFSET, EVALUATION_SEED_STRIDE

DEFAULTS = EvaluationConfig()


def int_at_least(low: int, flag: str):
    """An argparse ``type`` taking an integer >= ``low`` for ``flag``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be an integer, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{flag} must be an integer >= {low}, got {value}")
        return value

    return parse


def patience_setting(flag: str = "--patience"):
    """An argparse ``type`` taking ``flag``'s patience setting: an integer >= 0 (steps without
    descending) or ``off`` (:data:`~safeland.config.NO_PATIENCE`)."""
    steps = int_at_least(0, flag)

    def parse(text: str) -> int | str:
        if text == NO_PATIENCE:
            return text
        try:
            return steps(text)
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(
                f"{flag} must be an integer >= 0 (steps without descending) or "
                f"{NO_PATIENCE!r}, got {text!r}"
            ) from None

    return parse


def agent_specs(values: list[str]) -> list[str]:
    """The agent specs of ``--agents`` words, each one spec or several comma-separated:
    ``--agents a b``, ``--agents a,b`` and ``--agents a,b c`` name the same agents."""
    return [spec for value in values for spec in value.split(",") if spec]


def note_deployed_patience(agent, ev: EvaluationConfig) -> None:
    """Say so when ``agent`` flies with the patience its model's record deploys it with (no
    ``--patience`` given): nothing a user did not type changes how an agent flies unseen."""
    from safeland.agents import PatientAgent

    if ev.patience is None and isinstance(agent, PatientAgent):
        print(f"note: {agent.name} flies with the patience its model's record deploys: after "
              f"{agent.patience} steps without descending it descends (--patience off: as "
              "trained)")  # fmt: skip


def _add_int_argument(parser: argparse.ArgumentParser, flag: str, low: int, default: int,
                      help: str) -> None:  # fmt: skip
    """An integer ``flag`` that must be at least ``low``; ``help`` gets the default appended."""
    parser.add_argument(
        flag, type=int_at_least(low, flag), default=default, help=f"{help} (default {default})"
    )


def add_episode_arguments(parser: argparse.ArgumentParser) -> None:
    _add_int_argument(parser, "--episodes", 1, DEFAULTS.episodes, "episodes per agent")
    _add_int_argument(
        parser,
        "--seed",
        0,
        DEFAULTS.seed,
        f"evaluation seed S: episode k is seeded {EVALUATION_SEED_OFFSET} + "
        f"{EVALUATION_SEED_STRIDE} S + k, "
        f"disjoint from training seeds, which stay below {EVALUATION_SEED_OFFSET}",
    )
    parser.add_argument("--out", type=Path, required=True, help="output directory (new or empty)")
    parser.add_argument(
        "--scene",
        default=None,
        help="scene or scene set, e.g. checkerboard, urban:17, urban:1000-1049,meadow:1000-1049 "
        "(each episode's seed draws its scene from a set), or a scene file "
        "(default: the configured one)",
    )
    parser.add_argument(
        "--train-scenes",
        default=None,
        metavar="SPEC",
        help="the scene set the agent was trained on (e.g. urban:0-99,meadow:0-99): refuse to "
        "evaluate on any of its scenes (held-out protocol)",
    )
    parser.add_argument(
        "--reward",
        default=None,
        choices=sorted(REWARD_PRESETS),
        help="reward preset for the recorded rewards (default: the configured one)",
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help="JSON file of an EnvConfig (EnvConfig.to_dict()), or an evaluation directory's "
        "config.json, to evaluate in the configuration an agent was trained with",
    )
    parser.add_argument(
        "--env",
        action="append",
        default=[],
        metavar="SECTION__FIELD=VALUE",
        help="set one env config field, e.g. --env randomize__noise=4 --env camera__fov_deg=60 "
        "(repeatable; applied after --config)",
    )
    _add_int_argument(
        parser, "--num-envs", 1, DEFAULTS.num_envs, "episodes flown at once in the batched env"
    )
    parser.add_argument(
        "--stochastic",
        action="store_true",
        help="sample trained policies' actions instead of taking the most likely one",
    )
    parser.add_argument(
        "--patience",
        type=patience_setting(),
        default=None,
        metavar="STEPS|off",
        help="bound every lattice agent's patience: after STEPS steps without descending it "
        "descends every step; off flies every agent unbounded (default: each agent as built: "
        "the explicit planners with their own 60, a policy with the bound its model's record "
        "NAME.json deploys it with, e.g. the shipped segmenter-copy-ppo-64.zip's 60, other "
        "policies unbounded)",
    )
    parser.add_argument(
        "--algo",
        default=None,
        help="SB3 algorithm of a .zip agent (default: read from the file: PPO, SAC, A2C, DQN)",
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="replace the results in an existing --out"
    )
    parser.add_argument("--plot", action="store_true", help="also draw the figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def read_config_file(path: Path) -> EnvConfig:
    """The EnvConfig of a ``--config`` JSON file (``EnvConfig.to_dict()``, or an evaluation
    directory's ``config.json`` with it under ``env``); every error names the file."""
    if not path.is_file():
        raise FileNotFoundError(f"--config file {str(path)!r} does not exist")
    try:
        data = load_json(read_user_text(path, MAX_TEXT_FILE_BYTES, "--config file"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--config file {str(path)!r} is not JSON: {exc}") from None
    if isinstance(data, dict) and "env" in data:
        data = data["env"]  # an evaluation directory's config.json
    try:
        return EnvConfig.from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"--config file {str(path)!r}: {exc}") from None


def env_config(args: argparse.Namespace) -> EnvConfig:
    """The EnvConfig from ``--config``, ``--scene`` and ``--reward``; the scene is checked,
    and with ``--train-scenes`` found disjoint from the training scenes."""
    from safeland.sim.scenes.make import make_scenes
    from safeland.sim.scenes.spec import check_disjoint

    cfg = EnvConfig()
    if args.config is not None:
        cfg = read_config_file(args.config)
    changes = parse_env_overrides(args.env, cfg)
    if args.scene is not None:
        changes["scene__name"] = args.scene
    if args.reward is not None:
        changes["reward"] = args.reward
    cfg = cfg.replace(**changes) if changes else cfg
    make_scenes(cfg.scene)[0]  # raises ConfigError naming the known scenes
    if getattr(args, "train_scenes", None):
        check_disjoint(args.train_scenes, cfg.scene.name)
    return cfg


def evaluation_config(args: argparse.Namespace) -> EvaluationConfig:
    return EvaluationConfig(
        episodes=args.episodes,
        seed=args.seed,
        num_envs=args.num_envs,
        deterministic=not args.stochastic,
        patience=args.patience,
    )
