"""The documentation site (mkdocs.yml, docs/): the strict build passes, and the generated
pages (CLI reference, tasks' manual) list every subcommand, option and task.

``mkdocs build --strict`` fails on a broken link, a page missing from the nav, a failed
``:::`` API import or a hook error; the docs packages come with the ``docs`` extra (and with
``dev``, so that the README's test command runs this test).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS_PACKAGES = ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python")
MISSING = [name for name in DOCS_PACKAGES if importlib.util.find_spec(name.split(".")[0]) is None
           or importlib.util.find_spec(name) is None]
needs_docs = pytest.mark.skipif(
    bool(MISSING), reason=f"the docs extra is not installed (pip install -e '.[docs]'): "
    f"no {', '.join(MISSING)}")


def _hook(name: str):
    """The MkDocs hook module ``docs/hooks/NAME.py``, loaded from its file."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / "hooks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@needs_docs
def test_the_site_builds_in_strict_mode(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stderr[-3000:]
    for page in ("cli-reference", "tasks-manual", "api", "changelog", "model"):
        assert (tmp_path / page / "index.html").stat().st_size > 10_000, page
    api = (tmp_path / "api" / "index.html").read_text()
    for name in ("tasks.onewheel.load", "tasks.policies.run_policy", "tasks.gym_env.OneWheelEnv"):
        assert f'id="{name}"' in api, name  # the tasks on the API page
    for page in ("reproducing", "fit-2026-12", "fit-2026-12-round2", "fit-2026-12-round3"):
        # numbers rendered from the result files
        html = (tmp_path / page / "index.html").read_text()
        assert "{{" not in html and "results-table" not in html, page


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def test_the_cli_reference_lists_every_subcommand_and_option():
    from onewheel_mj.cli import build_parser

    parser = build_parser()
    page = _hook("cli_reference").render(parser)
    subcommands = _subcommands(parser)
    assert len(subcommands) >= 10
    for name, sub in subcommands.items():
        assert f"## onewheel {name}\n" in page, name
        section = page.split(f"## onewheel {name}\n", 1)[1].split("\n## onewheel ", 1)[0]
        for action in sub._actions:
            for flag in action.option_strings:
                if flag not in ("-h", "--help"):
                    assert f"`{flag}" in section or f", {flag}" in section, (name, flag)


def test_the_tasks_manual_lists_every_registered_task():
    from onewheel_mj.tasks import ALL_TASKS

    hook = _hook("tasks_manual")
    assert [name for name, _, _ in hook.tasks()] == list(ALL_TASKS)
    page = hook.render()
    for name in ALL_TASKS:
        assert f"| `{name}` |" in page, name
    for section in ("Action Space", "Observation Space", "Rewards", "Arguments"):
        assert f"## {section}\n" in page, section
    prose = [line for line in page.splitlines() if not line.startswith("```")]
    assert not [line for line in prose if "``" in line or ":func:" in line]  # reST converted
