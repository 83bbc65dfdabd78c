"""hoverlab: dynamics, feedback control and RL for drones. Every subcommand has --help and --json.

The command line is a package: one module per command, listed once in :data:`COMMANDS` (name -> module).
Each command module defines ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``; the
module is imported only when its command runs or its ``--help`` is asked for, so ``hoverlab --help`` stays fast.

Exit codes: 0 success, 1 the run completed but failed its purpose (target missed, envelope left,
certificate "unstable"), 2 bad input (including a simulation that diverged or exceeded its work limit
because of the input), 3 an internal error (a bug in hoverlab), 130 interrupted. With ``--json`` every
failure also prints ``{"error": ..., "option": ..., "exit_code": ...}`` on stdout; no path prints a
traceback (set ``HOVERLAB_DEBUG=1`` to see one for an internal error). Output files go under
``hoverlab-out/`` by default and are written atomically: a failed command leaves no partial file.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .. import __version__
from .._validate import DivergenceError, HoverlabError


class UsageError(HoverlabError):
    """A command line argparse could not parse (unknown option, bad choice, a value of the wrong type)."""


class _Parser(argparse.ArgumentParser):
    """argparse that raises :class:`UsageError` instead of exiting, so ``--json`` can report it too."""

    def error(self, message):
        option = None
        if message.startswith("argument "):
            option = message[len("argument "):].split(":", 1)[0].split("/")[0].strip() or None
        command = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        exc = UsageError(f"{message} (see '{self.prog} --help')", option)
        exc.command = command
        raise exc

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
    "realitygap": "realitygap",
    "sweep": "sweep",
    "tune": "tune",
    "grade": "grade",
}


def _module(name: str):
    return importlib.import_module(f"{__name__}.{COMMANDS[name]}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hoverlab", description=__doc__.split("\n\n")[0])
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
    print(f"hoverlab{' ' + command if command else ''}: error: {message}", file=sys.stderr)
    return code


def _option(command: str, exc) -> str | None:
    """The CLI option at fault: the error's own ``option``, mapped through the command's ``OPTION_OF``."""
    option = getattr(exc, "option", None)
    if option is None or option.startswith("-"):
        return option
    try:
        mapping = getattr(_module(command), "OPTION_OF", {})
    except Exception:  # an unknown command has no mapping
        mapping = {}
    return mapping.get(option, option)


def main(argv=None) -> int:
    as_json = _wants_json(argv)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except UsageError as exc:
        return _fail(getattr(exc, "command", ""), " ".join(str(exc).split()), 2, as_json, exc.option)
    try:
        return int(args.func(args) or 0)
    except (HoverlabError, DivergenceError, ValueError, KeyError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        return _fail(args.command, message, 2, as_json, _option(args.command, exc))
    except KeyboardInterrupt:
        print(f"hoverlab {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader closed early (`hoverlab ... | head`): stop quietly, as other command-line tools do, and
        # point stdout at devnull so the interpreter's final flush does not raise again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:
        return _fail(args.command, str(exc), 2, as_json)
    except Exception as exc:  # a bug in hoverlab: say so in one line, keep the traceback for HOVERLAB_DEBUG
        if os.environ.get("HOVERLAB_DEBUG"):
            raise
        return _fail(args.command, f"internal error: {type(exc).__name__}: {exc} (set HOVERLAB_DEBUG=1 for the "
                     "traceback, and please report it)", 3, as_json)
