"""Markdown for the docs: one table helper, and one rule for replacing a generated block.

Every table the reports write goes through :func:`markdown_table` (pandas'
``DataFrame.to_markdown``, which needs ``tabulate``: the ``train`` extra), so the tables
share one layout and no cell can break a row (a ``|`` inside a cell is escaped).  A
generated block sits between two occurrences of a marker (``<!-- qft_report -->``) and
is headed by the command that wrote it (:func:`write_between_markers`,
:func:`invocation`), so a reader can rerun it.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any

#: how a cell's value becomes its text: a format spec for ``format`` (``".3f"``) or a
#: function of the value
Format = str | Callable[[Any], str]


def _pandas():
    try:
        import pandas as pd
        import tabulate  # noqa: F401  (DataFrame.to_markdown needs it)
    except ImportError as exc:
        raise ImportError(f"reports.markdown.markdown_table needs pandas and tabulate "
                          f"({exc.name} is missing): pip install 'suspension_env[train]'"
                          ) from exc
    return pd


def _cell(value: Any, fmt: Format | None, missing: str) -> str:
    if value is None:
        return missing
    if isinstance(value, str):
        text = value
    elif callable(fmt):
        text = fmt(value)
    elif fmt is not None:
        text = format(value, fmt)
    else:
        text = str(value)
    return text.replace("|", "\\|")


def markdown_table(rows: Sequence[Mapping[str, Any]] | Sequence[Sequence[Any]],
                   columns: Sequence[str] | Mapping[str, str] | None = None,
                   formats: Mapping[str, Format] | None = None, missing: str = "-") -> str:
    """A Markdown (GitHub pipe) table of ``rows``, without a trailing newline.

    Args:
        rows: dicts (their keys pick the columns) or sequences (one value per column, in
            ``columns`` order).
        columns: for dict rows, the keys in order (a list) or ``{key: header}`` (the
            header shown; default: every key of the first row, as headers); for sequence
            rows, the headers (required).
        formats: per column (its key, or its header for sequence rows), how a value that
            is not a string becomes text: a format spec (``".3f"``, ``"+.1f"``) or a
            function.  Strings are shown as they are, other values by ``str``.
        missing: the text of a ``None`` value or of a key a dict row lacks.

    Raises:
        ValueError: a sequence row of the wrong length, no columns for sequence rows, or
            a ``formats`` key that names no column.
    """
    pd = _pandas()
    dict_rows = bool(rows) and isinstance(rows[0], Mapping)
    if columns is None:
        if not rows:
            raise ValueError("markdown_table: no rows and no columns")
        if not dict_rows:
            raise ValueError("markdown_table: sequence rows need their headers (columns=)")
        columns = list(rows[0])
    if isinstance(columns, Mapping):
        keys, headers = list(columns), list(columns.values())
    else:
        keys = headers = list(columns)
    formats = dict(formats or {})
    unknown = sorted(set(formats) - set(keys))
    if unknown:
        raise ValueError(f"markdown_table: formats for {unknown}, which are not columns "
                         f"(the columns: {keys})")
    cells = []
    for i, row in enumerate(rows):
        if isinstance(row, Mapping):
            values = [row.get(k) for k in keys]
        else:
            values = list(row)
            if len(values) != len(keys):
                raise ValueError(f"markdown_table: row {i} has {len(values)} values for "
                                 f"{len(keys)} columns {headers}")
        cells.append([_cell(v, formats.get(k), missing) for k, v in zip(keys, values)])
    frame = pd.DataFrame(cells, columns=[h.replace("|", "\\|") for h in headers])
    return frame.to_markdown(index=False, tablefmt="github", disable_numparse=True)


def check_markers(path: str | os.PathLike, mark: str) -> None:
    """Refuse a file that has no generated block for ``mark`` (fewer than two
    occurrences), before a long run computes what would go there."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such Markdown file to write the {mark} block "
                                "into")
    n = path.read_text().count(mark)
    if n < 2:
        raise ValueError(f"{path} has {n} occurrence(s) of {mark}; a generated block lies "
                         "between two of them (add the pair where the block goes)")


def write_between_markers(path: str | os.PathLike, mark: str, text: str,
                          command: str) -> None:
    """Replace what lies between the first two occurrences of ``mark`` in the Markdown
    file ``path`` by ``text``, headed by the ``command`` that generated it (an error if
    the file lacks the pair: :func:`check_markers`)."""
    check_markers(path, mark)
    path = pathlib.Path(path)
    head, _, rest = path.read_text().partition(mark)
    _, _, tail = rest.partition(mark)
    path.write_text(f"{head}{mark}\n(generated by `{command}`)\n\n{text}\n{mark}{tail}")


def invocation(prog: str, argv: Sequence[str] | None = None) -> str:
    """The command line a ``--write`` header names: ``prog`` and the arguments of this
    run (``argv`` when a script's ``main`` was called with them, else ``sys.argv``)."""
    return " ".join([prog, *(sys.argv[1:] if argv is None else argv)])


def write_parser(mark: str | None = None) -> argparse.ArgumentParser:
    """The options of a command that runs another one and writes its tables into a doc:
    ``--write FILE`` and, where ``mark`` (the default marker name) is given,
    ``--mark NAME``.  A parent parser (``parents=[...]``, no ``-h`` of its own), and on
    its own the parser that picks these options out of a command line
    (:func:`split_write_arguments`)."""
    ap = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    ap.add_argument("--write", required=True, metavar="FILE",
                    help="the Markdown file whose generated block is replaced")
    if mark is not None:
        ap.add_argument("--mark", default=mark, metavar="NAME",
                        help=f"the block's markers, <!-- NAME --> (default {mark})")
    return ap


def split_write_arguments(argv: Sequence[str], mark: str | None = None
                          ) -> tuple[argparse.Namespace, list[str]]:
    """``(the write options, the other arguments in their order)`` of ``argv``, so the
    others can go to the command that computes the tables unchanged."""
    return write_parser(mark).parse_known_args(list(argv))


__all__ = ["Format", "check_markers", "invocation", "markdown_table",
           "split_write_arguments", "write_between_markers", "write_parser"]
