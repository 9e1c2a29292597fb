"""``agents.search`` with its table written into a doc.

``python -m reports.search <the agents.search arguments> --write FILE`` runs (or, with
``--report``, rebuilds) the search exactly as ``python -m agents.search`` does and
replaces the block between the ``<!-- search:<name> -->`` markers of ``FILE`` with its
table (``<name>``: ``--name``, else the candidates file's name), headed by this command
line.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from agents import search
from agents.tables import search_markdown

from .markdown import check_markers, invocation, split_write_arguments, write_between_markers
from .markdown import write_parser as _write_parser

PROG = "python -m reports.search"


def parser() -> argparse.ArgumentParser:
    """``agents.search``'s options and ``--write FILE``."""
    return argparse.ArgumentParser(
        prog=PROG, add_help=False, allow_abbrev=False,
        parents=[search.parser(), _write_parser()],
        description="Run agents.search and write its table between the "
        "<!-- search:<name> --> markers of a Markdown file.")


def main(argv: Sequence[str] | None = None) -> dict:
    """Run the search, write its table into ``--write``; returns the search's record."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser().parse_args(argv)
    opts, rest = split_write_arguments(argv)
    mark = f"<!-- search:{search.record_name(args.space, args.name)} -->"
    check_markers(opts.write, mark)
    record = search.main(rest)
    write_between_markers(opts.write, mark, search_markdown(record), invocation(PROG, argv))
    return record


if __name__ == "__main__":
    main()


__all__ = ["PROG", "main", "parser"]
