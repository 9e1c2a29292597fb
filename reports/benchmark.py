"""``agents.benchmark`` with its tables written into a doc.

``python -m reports.benchmark <the agents.benchmark arguments> --write FILE [--mark NAME]``
runs the benchmark exactly as ``python -m agents.benchmark`` does (the same files in
``--out``) and replaces the block between the ``<!-- NAME -->`` markers of ``FILE``
(default ``benchmark``) with the tables it prints, headed by this command line
(``--tables grid``: the grid's aggregate and its bar per cell alone, for a whole grid).  The
benchmark lives on the agents' floor and knows nothing of documents; this command is
the one that writes them.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from agents import benchmark

from .markdown import check_markers, invocation, write_between_markers
from .markdown import write_parser as _write_parser

PROG = "python -m reports.benchmark"
#: the markers' default name
MARK = "benchmark"


def write_options() -> argparse.ArgumentParser:
    """``--write FILE``, ``--mark NAME`` and ``--tables {all,grid}`` (a parent parser)."""
    ap = _write_parser(MARK)
    ap.add_argument("--tables", choices=("all", "grid"), default="all",
                    help="the tables written: all that the benchmark prints (default), or "
                    "the grid's aggregate and its bar per cell")
    return ap


def parser() -> argparse.ArgumentParser:
    """``agents.benchmark``'s options and ``--write FILE``, ``--mark NAME``."""
    return argparse.ArgumentParser(
        prog=PROG, add_help=False, allow_abbrev=False,
        parents=[benchmark.parser(), write_options()],
        description="Run agents.benchmark and write the tables it prints between the "
        "<!-- NAME --> markers of a Markdown file.")


def main(argv: Sequence[str] | None = None) -> dict:
    """Run the benchmark, write its tables into ``--write``; returns what
    ``agents.benchmark.main`` returns."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser().parse_args(argv)  # (every argument checked before the episodes run)
    opts, rest = write_options().parse_known_args(argv)
    mark = f"<!-- {opts.mark} -->"
    check_markers(opts.write, mark)
    result = benchmark.main(rest)
    text = result["grid_markdown"] if opts.tables == "grid" else result["markdown"]
    if not text:
        raise SystemExit("--tables grid: the run has no grid tables (it needs more than "
                         "one cell and passive)")
    write_between_markers(opts.write, mark, text, invocation(PROG, argv))
    return result


if __name__ == "__main__":
    main()


__all__ = ["MARK", "PROG", "main", "parser", "write_options"]
