"""hoverlab: dynamics, feedback control and RL for drones. Every subcommand has --help and --json.

The command line is a package: one module per command, listed once in :data:`COMMANDS` (name -> module).
Each command module defines ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``; the
module is imported only when its command runs or its ``--help`` is asked for, so ``hoverlab --help`` stays fast.

Exit codes: 0 success, 1 the run completed but failed its purpose (target missed, certificate "unstable"),
2 bad input, 3 an internal error (a bug in hoverlab), 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .. import __version__
from .._validate import DivergenceError, HoverlabError

#: command name -> module under ``hoverlab.cli`` that implements it (the one registry of commands).
COMMANDS: dict[str, str] = {
    "tour": "tour",
    "lecture": "lecture",
    "lqr": "lqr",
    "analyze": "analyze",
    "export": "export",
    "fly": "fly",
    "rl": "rl",
    "train": "train",
    "grade": "grade",
}


def _module(name: str):
    return importlib.import_module(f"{__name__}.{COMMANDS[name]}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hoverlab", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"hoverlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        mod = _module(name)
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(func=mod.run)
    return parser


def _wants_json(argv) -> bool:
    return "--json" in (argv if argv is not None else sys.argv[1:])


def _fail(command: str, message: str, code: int, as_json: bool, option: str | None = None) -> int:
    if as_json:
        from ._common import dump_json

        print(dump_json({"error": message, "option": option, "exit_code": code}))
    print(f"hoverlab {command}: error: {message}", file=sys.stderr)
    return code


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    as_json = _wants_json(argv)
    try:
        return int(args.func(args) or 0)
    except (HoverlabError, DivergenceError, ValueError, KeyError) as exc:
        return _fail(args.command, str(exc), 2, as_json, getattr(exc, "option", None))
    except KeyboardInterrupt:
        print(f"hoverlab {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        return _fail(args.command, str(exc), 2, as_json)
    except Exception as exc:  # a bug in hoverlab: say so in one line, keep the traceback for HOVERLAB_DEBUG
        if os.environ.get("HOVERLAB_DEBUG"):
            raise
        return _fail(args.command, f"internal error: {type(exc).__name__}: {exc} (set HOVERLAB_DEBUG=1 for the "
                     "traceback, and please report it)", 3, as_json)
