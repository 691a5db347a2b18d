"""Command-line entry of the training scripts: bad input is one line and exit status 2."""

from __future__ import annotations

import sys


def run(main, prog: str) -> int:
    """``main()``; a ValueError, a file that is missing or cannot be written, invalid YAML or
    a Gymnasium error (unknown env id, bad seed) is printed as ``PROG: error: ...`` and gives
    exit status 2 instead of a traceback."""
    import gymnasium
    import yaml

    try:
        return int(main() or 0)
    except (ValueError, OSError, yaml.YAMLError, gymnasium.error.Error) as exc:
        msg = " ".join(str(exc).split())
        print(f"{prog}: error: {msg}", file=sys.stderr)
        return 2
