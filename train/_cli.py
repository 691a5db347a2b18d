"""Command-line entry of the training scripts: bad input is one line and exit status 2."""

from __future__ import annotations


def run(main, prog: str) -> int:
    """``main()`` through the project CLI's :func:`~spaceplane_env.errors.report_errors`
    (a ValueError, a missing or unwritable file, invalid YAML or a Gymnasium error: one line
    ``PROG: error: ...``, exit status 2)."""
    from spaceplane_env.errors import report_errors

    return report_errors(main, prog)
