"""Reading a Markdown pipe table back, for tests of the tables' contents (the layout's
padding is the table helper's, ``agents.tables.markdown_table``)."""

from __future__ import annotations


def table_rows(text: str) -> list[list[str]]:
    """Every row of the pipe tables in ``text`` (the header included, the ``---`` rule
    left out) as its stripped cells."""
    rows = []
    for line in text.splitlines():
        line = line.strip()
        if not (line.startswith("|") and line.endswith("|")):
            continue
        cells = [c.strip() for c in line[1:-1].split("|")]
        if all(set(c) <= set("-: ") for c in cells):
            continue
        rows.append(cells)
    return rows
