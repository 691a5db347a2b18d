"""The ``spaceplane`` command line.

Each sub-command lives in its own module of this package and exposes
``register(subparsers)``, which adds an ``argparse`` sub-parser whose ``func`` default
takes the parsed namespace and returns an exit code. Modules are discovered, so a new
sub-command is a new file.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from spaceplane_env.errors import report_errors


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spaceplane",
        description="FSSC-12 spaceplane TVC attitude-control environment and tools.",
    )
    from spaceplane_env import __version__

    parser.add_argument("--version", action="version", version=f"spaceplane_env {__version__}")
    # dest is not "command": ``evaluate`` has a --command option of its own
    sub = parser.add_subparsers(dest="subcommand", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        # name the sub-command whose options these are not (the top-level parser would)
        sub = next(a for a in parser._actions if a.dest == "subcommand")
        sub.choices[args.subcommand].error(f"unrecognized arguments: {' '.join(extra)}")
    return report_errors(lambda: args.func(args), f"spaceplane {args.subcommand}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
