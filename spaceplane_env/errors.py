"""Bad input at a command-line entry point (`spaceplane`, the training scripts): one line naming
it and exit status 2, not a traceback."""

from __future__ import annotations

import sys


def report_errors(fn, prog: str) -> int:
    """``fn()`` as an exit status. A ValueError (a value out of range), an OSError (a file that
    is missing or cannot be written), invalid YAML or a Gymnasium error (unknown env id, bad
    seed) is printed as ``PROG: error: ...`` on one line and gives 2."""
    try:
        return int(fn() or 0)
    except (ValueError, OSError) as exc:
        msg = str(exc)
    except Exception as exc:
        # imported only on this path: the CLI's start-up does not pay for them
        import gymnasium
        import yaml

        if isinstance(exc, yaml.YAMLError):
            msg = f"not valid YAML: {exc}"
        elif isinstance(exc, gymnasium.error.Error):
            msg = str(exc)
        else:
            raise
    print(f"{prog}: error: {' '.join(msg.split())}", file=sys.stderr)
    return 2
