"""The public API is documented and typed: every public callable of ``suspension_env``,
``baselines`` and ``agents`` (the names in a public module's ``__all__``, or its
non-underscore names where it has none, defined in that module; a class's public
methods and properties) has a docstring and annotations for every parameter and its
return (``__init__``'s return and a property's setter excepted).  Every command-line
option has help text.  The API reference (mkdocs with mkdocstrings) builds from these
docstrings: ``tests/test_docs_build.py``."""

from __future__ import annotations

import argparse
import ast
import importlib
import inspect
import pathlib
import pkgutil

import pytest

from suspension_env.command_line import description

PACKAGES = ("suspension_env", "baselines", "agents")
ROOT = pathlib.Path(__file__).resolve().parent.parent


def public_modules(package: str) -> list[str]:
    """The importable public modules of ``package`` (no part of the name private)."""
    top = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(top.__path__, package + "."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return names


def public_callables(module) -> list[tuple[str, object]]:
    """``(qualified name, function)`` of the module's public functions, classes and the
    classes' public methods and properties (defined in the module itself)."""
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n in vars(module) if not n.startswith("_")]
    out = []
    for name in names:
        obj = getattr(module, name, None)
        if getattr(obj, "__module__", None) != module.__name__:
            continue  # (a re-export: checked where it is defined)
        if inspect.isfunction(obj):
            out.append((name, obj))
        elif inspect.isclass(obj):
            out.append((name, obj))
            for attr, member in vars(obj).items():
                if attr.startswith("_") and attr != "__init__":
                    continue
                if isinstance(member, (staticmethod, classmethod)):
                    member = member.__func__
                if isinstance(member, property):
                    member = member.fget
                if inspect.isfunction(member):
                    out.append((f"{name}.{attr}", member))
    return out


def missing(obj) -> list[str]:
    """What ``obj`` lacks: "docstring", and the parameters (or "return") without an
    annotation."""
    lacks = []
    if inspect.isclass(obj):
        return [] if (obj.__doc__ or "").strip() else ["docstring"]
    if obj.__name__ != "__init__" and not (obj.__doc__ or "").strip():
        lacks.append("docstring")
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return lacks
    params = list(sig.parameters.values())
    if params and params[0].name in ("self", "cls"):
        params = params[1:]
    lacks += [p.name for p in params if p.annotation is inspect.Parameter.empty]
    if obj.__name__ != "__init__" and sig.return_annotation is inspect.Signature.empty:
        lacks.append("return")
    return lacks


def _modules():
    import suspension_env  # noqa: F401  (the envs' compiled modules import in order)
    return [m for package in PACKAGES for m in public_modules(package)]


@pytest.mark.parametrize("module_name", _modules())
def test_every_public_callable_is_documented_and_annotated(module_name):
    module = importlib.import_module(module_name)
    gaps = {name: lacks for name, obj in public_callables(module) if (lacks := missing(obj))}
    assert not gaps, f"{module_name}: {gaps}"


def _calls(name: str) -> list[tuple[str, int, ast.Call]]:
    """Every call of ``name`` in the project's code (packages, reports/, benchmarks/,
    train.py), read from the source: ``<something>.name(...)`` and ``name(...)``."""
    files = [p for pkg in (*PACKAGES, "reports", "benchmarks") for p in (ROOT / pkg).rglob("*.py")]
    files.append(ROOT / "train.py")
    out = []
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and name in (getattr(node.func, "attr", None),
                                                       getattr(node.func, "id", None)):
                out.append((str(path.relative_to(ROOT)), node.lineno, node))
    return out


def _argument_calls() -> list[tuple[str, int, ast.Call]]:
    """Every ``add_argument(...)`` call in the project's code."""
    return _calls("add_argument")


def test_every_option_of_every_script_has_help_text():
    """Read from the source: every ``add_argument`` in the packages, ``benchmarks/`` and
    ``train.py`` gives ``help=`` (so ``--help`` of every command explains each option)."""
    calls = _argument_calls()
    assert len(calls) > 100
    gaps = [f"{file}:{line}" for file, line, call in calls
            if not any(k.arg == "help" for k in call.keywords)]
    assert not gaps, f"options without help text: {gaps}"


def _parsers():
    """``(prog, parser)`` of every command line of the packages (their ``parser()``)."""
    out = []
    for module_name in _modules():
        module = importlib.import_module(module_name)
        make = getattr(module, "parser", None)
        if inspect.isfunction(make) and make.__module__ == module_name:
            out.append((module_name, make()))
    return out


def test_every_command_line_option_has_help_text():
    parsers = _parsers()
    assert {"agents.cli", "agents.benchmark", "agents.search", "agents.tuning",
            "agents.export"} <= {name for name, _ in parsers}
    gaps = {}
    for name, ap in parsers:
        assert ap.description, f"{name}: the parser has no description"
        for action in ap._actions:  # (argparse keeps its options there, documented so)
            if isinstance(action, argparse._HelpAction):
                continue
            if not action.help:
                gaps.setdefault(name, []).append(action.dest)
    assert not gaps, f"options without help text: {gaps}"


def test_a_command_description_is_its_docstring_s_whole_first_paragraph():
    doc = """First line of a sentence
    that wraps.

    Details that --help need not show.
    """
    assert description(doc) == "First line of a sentence that wraps."
    assert description("One line.") == "One line."
    for bad in (None, "", "  \n "):
        with pytest.raises(ValueError, match="no docstring"):
            description(bad)


def _text(node: ast.expr) -> str | None:
    """A string literal's text, also of literals joined by ``+`` (implicit joins parse as
    one literal); None for anything else."""
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        left, right = _text(node.left), _text(node.right)
        return None if left is None or right is None else left + right
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def test_every_command_describes_itself_in_whole_sentences():
    """Every ``ArgumentParser`` of the project is described by a written sentence or by
    its module docstring's whole first paragraph (``description(__doc__)``, or a report
    command's ``report_parser(PROG, __doc__, MARK)``), never by a first line cut
    mid-sentence; and each such paragraph ends as a sentence does."""
    described = [(file, line, next(k.value for k in call.keywords if k.arg == "description"))
                 for file, line, call in _calls("ArgumentParser")
                 if any(k.arg == "description" for k in call.keywords)]
    reports = [(file, line, call.args[1]) for file, line, call in _calls("report_parser")]
    assert len(described) > 20 and len(reports) >= 4
    bad, unfinished = [], []
    for file, line, value in described + reports:
        if (isinstance(value, ast.Call) and getattr(value.func, "id", None) == "description"
                and len(value.args) == 1):
            value = value.args[0]
        if isinstance(value, ast.Name) and value.id == "doc" and file == "reports/markdown.py":
            continue  # (report_parser itself: its callers are checked)
        if isinstance(value, ast.Name) and value.id == "__doc__":
            text = description(ast.get_docstring(ast.parse((ROOT / file).read_text()),
                                                 clean=False))
        elif _text(value) is not None:
            text = _text(value)
        else:
            bad.append(f"{file}:{line}")
            continue
        if not text.rstrip().endswith((".", "?", ")")):
            unfinished.append(f"{file}:{line}: ...{text[-60:]!r}")
    assert not bad, f"descriptions neither a sentence nor description(__doc__): {bad}"
    assert not unfinished, f"descriptions that stop mid-sentence: {unfinished}"
