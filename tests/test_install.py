"""The README's two Quickstart commands, in order, in ONE fresh virtual environment, leave a
working ``onewheel`` in every directory (issue 11: numba's cache used to land in
site-packages during the first command and, left behind by ``pip install -e``, turned
``onewheel_mj`` into a namespace package that hid the editable install).

Slow (a fresh venv and two installs: minutes), so it is run with ``pytest -m slow``. The
commands are read from the README, as ``.ci/run`` reads the second one. ``reproduce`` runs
with ``--quick`` (the README's default takes its 16 seeds); that changes nothing the
installs see: numba compiles and caches the callbacks on the first run either way.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _quickstart(tag: str) -> str:
    text = (ROOT / "README.md").read_text()
    match = re.search(rf"<!-- quickstart:{tag} -->\s*```bash\s*\n(.+?)\n```", text, re.S)
    assert match, f"no quickstart:{tag} command in README.md"
    return match.group(1).strip()


@pytest.mark.slow
def test_the_two_quickstart_commands_in_one_venv_leave_a_working_cli_everywhere(tmp_path):
    main_cmd, test_cmd = _quickstart("main"), _quickstart("test")
    assert main_cmd == "pip install . && onewheel reproduce"
    assert test_cmd == 'pip install -e ".[dev]" && python -m pytest'
    # A clean copy of the checkout (no build/, no egg-info, no venvs), as a fresh clone.
    source = tmp_path / "onewheel-mj"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        "build", "*.egg-info", ".git", ".venv", ".ci-venv", "__pycache__", ".*_cache"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    cache = tmp_path / "cache"  # a fresh user cache: numba compiles on the first run
    env = {**os.environ, "PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}",
           "VIRTUAL_ENV": str(venv), "XDG_CACHE_HOME": str(cache), "MUJOCO_GL": "egl"}
    for key in ("PYTHONPATH", "NUMBA_CACHE_DIR", "PYTHONHOME"):
        env.pop(key, None)

    def sh(command: str, cwd: Path, timeout: float = 1800) -> str:
        out = subprocess.run(command, shell=True, cwd=cwd, env=env, capture_output=True,
                             text=True, timeout=timeout)
        assert out.returncode == 0, f"{command!r} failed in {cwd}:\n{out.stdout[-3000:]}\n" \
                                    f"{out.stderr[-3000:]}"
        return out.stdout

    # 1. The first command (reproduce --quick: see the module docstring).
    report = sh(main_cmd.replace("onewheel reproduce", "onewheel reproduce --quick"), source)
    assert "ratio to A" in report
    site = Path(subprocess.run([str(bindir / "python"), "-c", "import sysconfig; "
                                "print(sysconfig.get_paths()['purelib'])"], env=env,
                               capture_output=True, text=True, check=True).stdout.strip())
    installed = site / "onewheel_mj"
    assert installed.is_dir()
    leftovers = sorted(str(p.relative_to(site)) for p in installed.rglob("*")
                       if p.suffix in (".nbi", ".nbc"))
    assert leftovers == [], "numba cached into site-packages"
    assert list((cache / "onewheel-mj" / "numba").rglob("*.nbi")), "no user cache written"

    # 2. The second command, without its test run (the suite is run by CI on its own).
    sh(test_cmd.split(" && ")[0], source)

    # 3. The CLI from another directory: the editable install, not a namespace package.
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = sh('python -c "import onewheel_mj; print(onewheel_mj.__file__)"', elsewhere)
    assert Path(where.strip()).resolve() == (source / "onewheel_mj" / "__init__.py").resolve()
    assert sh("onewheel --version", elsewhere).startswith("onewheel-mj ")
    out = sh("onewheel run --duration 1 --settle 0.5", elsewhere)
    assert "body_acc" in out
