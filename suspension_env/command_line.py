"""What the package's command lines share: the description ``--help`` shows.

Every command takes its description from its module's docstring.  Its first line alone
is often half a sentence (a docstring wraps at the line length), so ``--help`` takes the
whole first paragraph, rejoined into one line.
"""

from __future__ import annotations


def description(doc: str | None) -> str:
    """The first paragraph of ``doc`` (a module's ``__doc__``) as one line: the text up
    to the first blank line, its lines joined by single spaces.

    Raises:
        ValueError: ``doc`` is None or blank (a module run without its docstring, as
            under ``python -OO``, or one that has none).
    """
    if doc is None or not doc.strip():
        raise ValueError("description: the module has no docstring to describe its "
                         "command with (run without -OO)")
    paragraph = doc.strip().split("\n\n", 1)[0]
    return " ".join(line.strip() for line in paragraph.splitlines())


__all__ = ["description"]
