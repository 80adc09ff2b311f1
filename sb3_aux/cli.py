"""The ``sb3-aux`` command line.

Each command group lives beside the code it drives and adds its own sub-commands through an
``add_commands(subparsers)`` function; the parser stores the handler as ``args.handler``. A
command that forwards flags it does not know to another program (``train``, ``enjoy``: rl-zoo3)
sets ``passes_extra_args=True`` and gets them as ``args.extra_args``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

COMMAND_MODULES = (
    "sb3_aux.envs.house_cli",
    "sb3_aux.envs.dataset_cli",
    "sb3_aux.evaluation_cli",
    "sb3_aux.zoo_cli",
)
"""Modules that add sub-commands (imported lazily: each pulls in its own dependencies)."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-aux", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True)
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).add_commands(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra_args = parser.parse_known_args(argv)
    if extra_args and not getattr(args, "passes_extra_args", False):
        parser.error(f"unrecognized arguments: {' '.join(extra_args)}")
    args.extra_args = extra_args
    try:
        return int(args.handler(args) or 0)
    except (ValueError, TypeError, FileNotFoundError) as error:  # bad input: its message, not a traceback
        print(f"sb3-aux {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
