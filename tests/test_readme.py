"""The README: its length, its examples run and print what it says, its shell commands are
accepted by the entry points' argument parsers, its generated table and links hold; the
long docs have a table of contents; no doc refers to an issue or to "this machine"."""

import argparse
import contextlib
import importlib
import importlib.util
import io
import pathlib
import re
import shlex

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))

#: the top-level packages whose modules count as the project's entry points
PROJECT_PACKAGES = ("agents", "baselines", "suspension_env")
#: the README's sections whose Python block a test below runs
TESTED_PYTHON_SECTIONS = ("Example", "Environments", "Baselines", "Agents")
#: docs longer than this many lines carry a "Contents" list after their title
LONG_DOC_LINES = 150


def _strip_fences(text: str):
    """(line, inside a fenced code block) for every line of a Markdown text."""
    fence = False
    for line in text.splitlines():
        if line.startswith("```"):
            fence = not fence
            yield line, True
        else:
            yield line, fence


def sections(text: str) -> dict[str, str]:
    """The text of each ``## `` section by its heading (code blocks are not headings)."""
    out, heading, lines = {}, None, []
    for line, fenced in _strip_fences(text):
        if not fenced and line.startswith("## "):
            if heading is not None:
                out[heading] = "\n".join(lines)
            heading, lines = line[3:].strip(), []
        else:
            lines.append(line)
    if heading is not None:
        out[heading] = "\n".join(lines)
    return out


def section(text: str, prefix: str) -> str:
    """The one ``## `` section whose heading starts with ``prefix``."""
    found = [body for heading, body in sections(text).items() if heading.startswith(prefix)]
    assert len(found) == 1, f"{len(found)} sections start with {prefix!r}"
    return found[0]


def python_block(text: str) -> str:
    """The first Python block of a Markdown text."""
    return text.split("```python", 1)[1].split("```", 1)[0]


def run_block(block: str, name: str, scope: dict | None = None) -> tuple[dict, str]:
    scope = {} if scope is None else scope
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, name, "exec"), scope)
    return scope, out.getvalue()


def test_readme_is_at_most_200_lines():
    n = len(README.read_text().splitlines())
    assert n <= 200, f"README.md has {n} lines"


def test_readme_example_runs_and_matches_the_quoted_value():
    text = README.read_text()
    _, printed = run_block(python_block(section(text, "Example")), "README example")
    value = float(re.search(r"a_w = ([0-9.]+) m/s\^2", printed).group(1))
    quoted = float(re.search(r"prints `a_w = ([0-9.]+) m/s\^2", text).group(1))
    assert value == quoted
    assert "uncomfortable" in printed


def test_readme_environments_example_runs():
    scope, printed = run_block(python_block(section(README.read_text(), "Environments")),
                               "README environments example")
    try:
        assert "comfort" in scope["info"]["reward_terms"] and "z_acc" in printed
        assert scope["venv"].num_envs == 64
    finally:
        scope["env"].close()
        scope["venv"].close()


def test_readme_baselines_example_runs():
    pytest.importorskip("stable_baselines3")
    scope, _ = run_block(python_block(section(README.read_text(), "Baselines")),
                         "README baselines example")
    assert scope["mean_return"] < 0 and scope["policy"].name == "skyhook"


def test_readme_agent_example_runs(monkeypatch):
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("safetensors")
    block = python_block(section(README.read_text(), "Agents"))
    path = re.search(r'load_policy\("([^"]+)"\)', block).group(1)
    if not (ROOT / path).is_dir():
        pytest.skip(f"{path} is not in this checkout")
    monkeypatch.chdir(ROOT)  # the block names the agent by its path in the repository
    _, printed = run_block(block, "README agent example")
    a_w = dict(re.findall(r"^(\S+): a_w = ([0-9.]+) m/s\^2$", printed, flags=re.M))
    assert len(a_w) == 2 and "passive" in a_w, printed
    agent = next(k for k in a_w if k != "passive")
    assert float(a_w[agent]) < float(a_w["passive"]), printed  # on one 5-s episode


def test_every_readme_python_block_is_run_by_a_test():
    for heading, body in sections(README.read_text()).items():
        if "```python" in body:
            assert heading.startswith(TESTED_PYTHON_SECTIONS), (
                f"the Python block under '## {heading}' is run by no test")
            assert body.count("```python") == 1, f"'## {heading}' has several Python blocks"


# -- the shell commands ---------------------------------------------------------------

def shell_commands(text: str) -> list[list[str]]:
    """The simple commands of the ```bash blocks: line continuations joined, comments
    dropped, split on ``&&``, ``||``, ``;`` and ``|``; each as its words."""
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
            lexer.whitespace_split = True
            command = []
            for word in [*lexer, ";"]:
                if word in ("&&", "||", ";", "|", "&"):
                    if command:
                        commands.append(command)
                    command = []
                else:
                    command.append(word)
    return commands


def entry_point(command: list[str]):
    """(target, argv) where ``command`` runs a project entry point (``python train.py``,
    ``python benchmarks/<script>.py``, ``python -m agents.<module>``, ...), else None."""
    words = list(command)
    while words and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*=\S*", words[0]):
        words.pop(0)  # environment assignments before the command
    if len(words) < 2 or words[0] not in ("python", "python3"):
        return None
    if words[1] == "-m":
        module = words[2]
        return (module, words[3:]) if module.split(".")[0] in PROJECT_PACKAGES else None
    script = words[1]
    return (script, words[2:]) if script.endswith(".py") and (ROOT / script).is_file() else None


README_ENTRY_POINTS = [ep for ep in map(entry_point, shell_commands(README.read_text())) if ep]


class _Parsed(Exception):
    """Raised in place of running an entry point once its arguments are parsed."""


def load_entry_point(target: str):
    try:
        if target == "train.py":  # a thin entry point: its command line is agents.cli's
            return importlib.import_module("agents.cli")
        if target.endswith(".py"):
            name = "readme_" + re.sub(r"\W", "_", target[:-3])
            spec = importlib.util.spec_from_file_location(name, ROOT / target)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            return module
        return importlib.import_module(target)
    except ModuleNotFoundError as e:
        if (e.name or "").split(".")[0] in PROJECT_PACKAGES:
            raise
        pytest.skip(f"{target} needs {e.name}, which is not installed")


def test_the_readme_runs_the_project_entry_points():
    targets = {target for target, _ in README_ENTRY_POINTS}
    assert "train.py" in targets and "agents.benchmark" in targets, targets


@pytest.mark.parametrize(("target", "argv"), README_ENTRY_POINTS,
                         ids=[shlex.join([t, *a])[:70] for t, a in README_ENTRY_POINTS])
def test_readme_command_is_accepted_by_its_parser(target, argv, monkeypatch):
    """The arguments parse with the entry point's own parser; nothing runs.  Where the
    module has a ``parser()`` it parses them; else its ``main`` runs only as far as its
    ``parse_args``, which is made to stop there."""
    module = load_entry_point(target)
    try:
        if hasattr(module, "parser"):
            module.parser().parse_args(argv)
            return
        real_parse_args = argparse.ArgumentParser.parse_args

        def parse_and_stop(self, args=None, namespace=None):
            raise _Parsed(real_parse_args(self, args, namespace))

        monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse_and_stop)
        with pytest.raises(_Parsed):
            module.main(argv)
    except SystemExit as e:
        pytest.fail(f"{target} refuses {shlex.join(argv)!r} (exit {e.code}; its message "
                    "is in the captured stderr)")


# -- the generated table, the links and the docs --------------------------------------

def test_readme_headline_is_one_generated_block_of_at_most_15_rows():
    text = README.read_text()
    mark = "<!-- headline -->"
    assert text.count(mark) == 2
    block = text.split(mark)[1]
    assert re.search(r"^\(generated by `python benchmarks/results_table.py .*--headline "
                     r"README\.md.*`\)$", block, flags=re.M)
    rows = [line for line in block.splitlines() if line.startswith("| ")][1:]  # no header
    assert 0 < len(rows) <= 15
    ids = [row.split("|")[1].strip() for row in rows]
    assert len(ids) == len(set(ids)), "one row per env id"


def test_readme_links_resolve_and_name_every_doc():
    text = README.read_text()
    targets = {m.split("#")[0] for m in re.findall(r"\]\(([^)\s]+)\)", text)
               if not re.match(r"[a-z]+:", m)}
    targets.discard("")
    for target in targets:
        assert (ROOT / target).exists(), f"README links to {target}, which does not exist"
    for doc in DOCS:
        assert doc.relative_to(ROOT).as_posix() in targets, f"README does not link {doc.name}"
    assert (ROOT / "LICENSE").is_file()


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to
    hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


@pytest.mark.parametrize("doc", [d for d in DOCS
                                 if len(d.read_text().splitlines()) > LONG_DOC_LINES],
                         ids=lambda d: d.name)
def test_long_doc_has_contents_of_its_sections(doc):
    text = doc.read_text()
    lines = text.splitlines()
    assert lines[0].startswith("# ") and lines[2] == "Contents:", (
        f"{doc.name}: no 'Contents:' list right after the title")
    listed = []
    for line in lines[4:]:
        if not line.startswith("- ["):
            break
        listed.append(line)
    expected = [f"- [{h}](#{github_anchor(h)})" for h in sections(text)]
    assert listed == expected


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda p: p.name)
def test_no_issue_references_and_no_this_machine(path):
    for n, (line, _) in enumerate(_strip_fences(path.read_text()), 1):
        if "github.com/" in line:
            continue  # a cited thread of another project
        assert not re.search(r"\bissues?\b", line, flags=re.I), f"{path.name}:{n}: {line}"
    flat = " ".join(path.read_text().split())
    assert not re.search(r"\bthis (\S+ )?machine\b", flat, flags=re.I), path.name
