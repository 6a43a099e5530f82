"""Every image the docs show exists, is small, and is made by ``scripts/figures.py``.

A page's ``![...](PATH)`` (and the README's ``docs/...`` images) must name a committed PNG
under the script's size limit that :data:`figures.FIGURES` lists, so that every figure can
be regenerated from the code; and every figure the script makes is shown by some page.
The cheapest figure (the comfort weighting: no run) is regenerated here and compared in
size and shape with the committed one.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _figures_script():
    """``scripts/figures.py`` as a module (registered first: its dataclass needs it)."""
    spec = importlib.util.spec_from_file_location("docs_figures", ROOT / "scripts" / "figures.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


figures = _figures_script()


def _referenced() -> dict[str, str]:
    """Image path under docs/ -> the first page that shows it."""
    found: dict[str, str] = {}
    for page in [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]:
        base = ROOT if page.name == "README.md" else DOCS
        for target in IMAGE.findall(page.read_text()):
            if "://" in target:
                continue
            path = (base / target).resolve().relative_to(DOCS.resolve()).as_posix()
            found.setdefault(path, page.name)
    return found


def test_every_image_a_page_shows_is_committed_small_and_made_by_the_script():
    shown = _referenced()
    assert len(shown) >= 5, shown
    for path, page in shown.items():
        image = DOCS / path
        assert image.is_file(), f"{page} shows {path}, which does not exist"
        assert image.read_bytes()[:8] == PNG_MAGIC, f"{path} is not a PNG"
        assert image.stat().st_size < figures.MAX_BYTES, (path, image.stat().st_size)
        assert path in figures.FIGURES, f"{page} shows {path}: not made by scripts/figures.py"


def test_every_figure_the_script_makes_is_shown_by_a_page():
    assert sorted(set(figures.FIGURES) - set(_referenced())) == []


def test_the_script_names_the_tutorials_controller_and_study():
    code, filename, words = figures._tutorial_pieces()
    assert filename.endswith(".py") and "def step" in code
    assert words[:2] == ["onewheel", "reproduce"] and "--plots" in words


def test_the_comfort_figure_regenerates(tmp_path, monkeypatch):
    pytest.importorskip("PIL")
    from PIL import Image

    monkeypatch.setattr(figures, "DOCS", tmp_path)
    size = figures.make("img/comfort-wk.png")
    assert 0 < size < figures.MAX_BYTES
    with Image.open(tmp_path / "img" / "comfort-wk.png") as new, Image.open(
            DOCS / "img" / "comfort-wk.png") as committed:
        assert new.size == committed.size and new.mode == "P"
