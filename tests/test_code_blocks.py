"""Every code block of the README and the docs pages runs as written, or says why not.

Each fenced ``python`` or ``bash`` block of ``README.md`` and ``docs/*.md`` is either run
here or preceded by a marker comment that names the reason it is not:

- ``<!-- fragment: REASON -->``: not complete on its own (it continues an earlier block,
  names a package of yours, or shows a line to adapt);
- ``<!-- long: REASON -->``: complete, but it takes more than a few seconds (a study);
- ``<!-- slow: REASON -->``: complete and run, but only with ``pytest -m slow`` (tens of
  seconds: a full 12 s run or more);
- ``<!-- quickstart:main -->`` / ``<!-- quickstart:test -->``: the Quickstart, run in a
  fresh venv by ``tests/test_install.py`` (slow) and ``.ci/run``;
- ``<!-- session: NAME -->``: one step of a page's session (the tutorial): the page's
  blocks of session NAME run in order in one directory, as one test, a block with
  ``title="FILE"`` written to FILE instead of run (it is a module a later block imports).

Python blocks run in a fresh interpreter in a temporary directory. Every ``onewheel``
command line of a shell block, run or not, is parsed by the real parser, so a renamed or
removed option fails here even where the command is too long to run.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARKER = re.compile(r"<!-- (fragment|long|slow|session): (\S.*?) -->"
                    r"|<!-- quickstart:(main|test) -->")
FENCE = re.compile(r'^```(\w+)(?:\s+title="([^"]+)")?\s*$')
# A block's time limit [s] (a slow one, on a loaded 2-core machine, takes about 35 s).
BLOCK_TIMEOUT = 180.0


def _blocks() -> list[tuple[str, str, str, str | None]]:
    """(where, language, code, marker) of every python/bash block, first copy of each
    (a session's blocks are kept in :data:`SESSIONS` instead)."""
    found, seen = [], set()
    for path in SOURCES:
        lines = path.read_text().splitlines()
        i = 0
        while i < len(lines):
            fence = FENCE.match(lines[i])
            if not fence:
                i += 1
                continue
            end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
            language = fence.group(1)
            previous = next((lines[j] for j in range(i - 1, -1, -1) if lines[j].strip()), "")
            marker = MARKER.search(previous)
            code = "\n".join(lines[i + 1:end]) + "\n"
            if marker and marker.group(1) == "session":
                key = f"{path.relative_to(ROOT)}:{marker.group(2)}"
                SESSIONS.setdefault(key, []).append((i + 1, language, fence.group(2), code))
            elif language in ("python", "bash") and code not in seen:
                seen.add(code)
                found.append((f"{path.relative_to(ROOT)}:{i + 1}", language, code,
                              marker.group(1) or "quickstart" if marker else None))
            i = end + 1
    return found


SESSIONS: dict[str, list[tuple[int, str, str | None, str]]] = {}
BLOCKS = _blocks()


def _cases(language: str) -> list:
    """The blocks of ``language`` to run: unmarked ones, and slow ones under -m slow."""
    return [pytest.param(w, c, id=w, marks=[pytest.mark.slow] if m == "slow" else [])
            for w, lang, c, m in BLOCKS if lang == language and m in (None, "slow")]


PYTHON = _cases("python")
SHELL_RUN = _cases("bash")


def _commands(code: str) -> list[str]:
    """The shell block's command lines, continuations joined, comments and blanks dropped."""
    joined = re.sub(r"\\\n\s*", " ", code)
    commands = []
    for line in joined.splitlines():
        words = shlex.split(line, comments=True)
        if words:
            commands.append(words)
    return commands


def test_the_docs_have_code_blocks_and_markers_name_a_reason():
    assert len(BLOCKS) >= 20 and len(PYTHON) >= 3
    for path in SOURCES:
        for line in path.read_text().splitlines():
            if line.startswith(("<!-- fragment", "<!-- long", "<!-- slow")):
                assert MARKER.search(line), f"{path.name}: marker without a reason: {line}"


def _run_block(language: str, code: str, cwd: Path) -> subprocess.CompletedProcess:
    """A python block in a fresh interpreter, a bash block under ``-euo pipefail``, in
    ``cwd``, with this interpreter's ``onewheel`` first on the PATH."""
    argv = [sys.executable, "-c", code] if language == "python" else [
        "bash", "-euo", "pipefail", "-c", code]
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=BLOCK_TIMEOUT,
                          env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
                               "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"})


@pytest.mark.parametrize("where,code", PYTHON)
def test_python_block_runs_alone(where, code, tmp_path):
    done = _run_block("python", code, tmp_path)
    assert done.returncode == 0, f"{where}:\n{code}\n{done.stderr[-2000:]}"


@pytest.mark.parametrize("where,code", SHELL_RUN)
def test_shell_block_runs(where, code, tmp_path):
    done = _run_block("bash", code, tmp_path)
    assert done.returncode == 0, f"{where}:\n{code}\n{done.stderr[-2000:]}"


@pytest.mark.parametrize("session", list(SESSIONS))
def test_session_runs_in_order(session, tmp_path):
    """A page's session (the tutorial): its files written, its blocks run in page order in
    one directory, each seeing what the blocks before it wrote."""
    page = session.rsplit(":", 1)[0]
    steps = SESSIONS[session]
    assert sum(title is None for _, _, title, _ in steps) >= 2, session
    for line, language, title, code in steps:
        if title:
            (tmp_path / title).write_text(code)
            continue
        assert language in ("python", "bash"), f"{page}:{line}: a {language} block runs how?"
        done = _run_block(language, code, tmp_path)
        assert done.returncode == 0, f"{page}:{line}:\n{code}\n{done.stderr[-2000:]}"


def test_every_onewheel_command_in_the_docs_parses():
    """Every ``onewheel ...`` line of every shell block, marked or not, against the parser
    (parsing only: no study runs)."""
    from onewheel_mj.cli import build_parser

    parser = build_parser()
    checked = 0
    for where, language, code, _ in BLOCKS:
        if language != "bash":
            continue
        for words in _commands(code):
            for command in " ".join(shlex.quote(w) for w in words).split(" && "):
                argv = shlex.split(command)
                if argv and argv[0] == "onewheel":
                    try:
                        parser.parse_args(argv[1:])
                    except SystemExit as exc:  # --version and --help exit 0
                        if exc.code:
                            pytest.fail(f"{where}: {command!r} does not parse (exit "
                                        f"{exc.code})")
                    checked += 1
    assert checked >= 30
