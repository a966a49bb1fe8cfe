"""``safeland info``: version, reward presets and the default configuration as JSON."""

from __future__ import annotations

import argparse
import json

import safeland
from safeland.config import REWARD_PRESETS, EnvConfig


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON document")


def run(args: argparse.Namespace) -> int:
    doc = {
        "version": safeland.__version__,
        "reward_presets": {k: v.__dict__ for k, v in REWARD_PRESETS.items()},
        "default_config": EnvConfig().to_dict(),
    }
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print(f"safeland {doc['version']}")
        print("reward presets: " + ", ".join(REWARD_PRESETS))
        print(json.dumps(doc["default_config"], indent=2))
    return 0
