"""The documentation site builds with warnings as errors (``mkdocs build --strict``:
every page, every link between them, and the API reference that mkdocstrings renders
from the docstrings), and the API pages cover every public module."""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import pytest

from tests.test_api import PACKAGES, public_modules

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_the_api_pages_name_every_public_module():
    import suspension_env  # noqa: F401  (the envs' compiled modules import in order)
    for package in PACKAGES:
        page = (ROOT / "docs" / "api" / f"{package}.md").read_text()
        listed = re.findall(r"^::: (\S+)$", page, flags=re.M)
        assert listed == public_modules(package), package


def test_the_site_builds_strictly(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet",
                        "--site-dir", str(tmp_path / "site")], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    html = (tmp_path / "site" / "api" / "agents" / "index.html").read_text()
    assert "run_or_resume" in html and "RunSpec" in html  # (rendered from the docstrings)
