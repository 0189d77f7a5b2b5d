"""The `sumie` command: the parser over every command group's module; user errors print one
line and exit 2."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from toolkit.allocator import keep_freed_memory
from toolkit.cli.args import Parser, add_view_args, configure_logging, seed_arg, timed_frames
from toolkit.cli.render import cmd_bench, cmd_meshes, cmd_render, cmd_textures
from toolkit.errors import ToolkitError


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Every command's parser; for a `command` defined here (render, bench, ...) only these: the
    other command modules and their argparse parsers cost 10-15 ms of a 0.45 s render."""
    from toolkit import __version__

    parser = Parser(prog="sumie", description="Real-time sumi-e rendering toolkit")
    parser.add_argument("--version", action="version", version=f"sumie {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, dest="log_verbose",
                        help="more messages (-v: each step, -vv: debug)")
    parser.add_argument("-q", action="store_true", dest="log_quiet", help="errors only")
    sub = parser.add_subparsers(dest="command", required=True)

    sub.add_parser("meshes", help="list the mesh catalogue").set_defaults(func=cmd_meshes)

    p = sub.add_parser("textures", help="write the procedural textures as PNG")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--seed", type=seed_arg, default=0, help="the paper's and brushes' seed (as a config's seed)")
    p.set_defaults(func=cmd_textures)

    p = sub.add_parser("render", help="render a catalogue mesh or a mesh file")
    p.add_argument("mesh")
    p.add_argument("-o", "--output", required=True)
    add_view_args(p)
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("bench", help="median GPU-synchronised frame time per mesh")
    p.add_argument("meshes", nargs="+")
    p.add_argument("--frames", type=timed_frames(), default=60)
    p.add_argument("--warmup", type=timed_frames(0), default=5)
    p.add_argument("--passes", action="store_true", help="also time each pass (GL timer queries, else glFinish brackets)")
    p.add_argument("--record", metavar="FILE.json", help="write the rows (and pass times) as JSON")
    add_view_args(p)
    p.set_defaults(func=cmd_bench)

    for name in () if command in sub.choices else COMMAND_MODULES:
        importlib.import_module(f"toolkit.cli.{name}").register(sub)
    return parser


# Modules that add their own subcommands: each has register(subparsers), called as the parser
# is built (the viewer's window libraries load only when `sumie view` runs).
COMMAND_MODULES = ("preprocess", "evaluate", "validate", "run", "tune", "animate", "view")


def command_name(argv: list[str]) -> str | None:
    """The subcommand `argv` names: its first word that is no option (the global options take
    no values); None when the top-level help comes first, which lists every command."""
    for arg in argv:
        if arg in ("-h", "--help"):
            return None
        if not arg.startswith("-"):
            return arg
    return None


def main(argv: list[str] | None = None) -> int:
    """Entry point: run a subcommand; a ToolkitError is one line on stderr and exit status 2."""
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(command_name(argv))
    args = parser.parse_args(argv)
    configure_logging(args.log_verbose, args.log_quiet)
    keep_freed_memory()
    warnings.formatwarning = lambda msg, *a, **k: f"warning: {msg}\n"
    try:
        args.func(args)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at exit
    except ToolkitError as exc:
        print(f"sumie: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sumie: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `sumie meshes | head`: the reader has what it wanted
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nothing left to flush at exit
        return 141  # 128 + SIGPIPE, as a shell reports a writer the pipe stopped
    return 0
