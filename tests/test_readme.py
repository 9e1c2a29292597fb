"""The README's example runs and prints what the README says."""

import contextlib
import io
import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs_and_matches_the_quoted_value():
    text = README.read_text()
    block = text.split("## Example", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, "README example", "exec"), {})
    printed = out.getvalue().strip()
    value = float(re.search(r"a_w = ([0-9.]+) m/s\^2", printed).group(1))
    quoted = float(re.search(r"prints `a_w = ([0-9.]+) m/s\^2", text).group(1))
    assert value == quoted
    assert "uncomfortable" in printed


def test_readme_baselines_example_runs():
    import pytest
    pytest.importorskip("stable_baselines3")
    text = README.read_text()
    block = text.split("## Baselines", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    scope = {}
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(block, "README baselines example", "exec"), scope)
    assert scope["mean_return"] < 0 and scope["policy"].name == "skyhook"
