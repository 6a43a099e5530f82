"""Installed from a wheel, the package finds its MJCF and adds no generic top-level names."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    # Build from a clean copy: a stale build/ in the checkout would hide a missing package
    # (setuptools reuses build/lib), and the build must not write into the checkout.
    source = tmp_path_factory.mktemp("source") / "onewheel-mj"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        "build", "*.egg-info", ".git", ".ci-venv", "__pycache__", ".*_cache", "*.rrd", "*.npz"))
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out),
                    str(source)], check=True, capture_output=True)
    (path,) = out.glob("onewheel_mj-*.whl")
    return path


def test_wheel_ships_the_mjcf_and_tasks_under_onewheel_mj_only(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert "onewheel_mj/models/onewheel_rig.xml" in names
    assert "onewheel_mj/tasks/__init__.py" in names
    top = {n.split("/", 1)[0] for n in names}
    assert top <= {"onewheel_mj", *(n for n in top if n.endswith(".dist-info"))}, top


def test_wheel_ships_every_subpackage_of_the_checkout(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for module in (ROOT / "onewheel_mj").rglob("*.py"):  # every module, at any depth
        relative = module.relative_to(ROOT).as_posix()
        assert relative in names, relative


def test_installed_wheel_loads_its_model_outside_the_checkout(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                    str(target), str(wheel)], check=True, capture_output=True)
    code = ("import onewheel_mj.model as m; p = m.model_path(); assert 'site' in p, p; "
            "import onewheel_mj.cli as c; c.build_parser(); import onewheel_mj.tasks; "
            "print(m.build_model().nq)")
    env = {"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"}
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "3"
