"""``mrsfd config show``: the default (the article's) configuration file."""

from __future__ import annotations

import argparse
import sys
from typing import Any


def add_parser(commands: Any) -> None:
    cfg = commands.add_parser("config", help="the configuration file")
    cfg_commands = cfg.add_subparsers(dest="config_command", required=True, metavar="ACTION")
    show = cfg_commands.add_parser("show", help="print the default (the article's) TOML")
    show.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    from mrsfd.config import article_toml

    sys.stdout.write(article_toml())
