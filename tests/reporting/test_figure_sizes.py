"""The committed figures read at a notebook's width: none wider than the style's cap, and no
text the style or the figure code sets under the smallest font."""

import ast
from pathlib import Path

import pytest
from PIL import Image

from traversa.reporting import style

ROOT = Path(__file__).resolve().parents[2]
FIGURES = sorted((ROOT / "reports" / "figures").glob("*.png"))
REPORTING = sorted((ROOT / "traversa" / "reporting").glob("*.py"))


def test_the_figures_are_found():
    assert len(FIGURES) >= 10


@pytest.mark.parametrize("png", FIGURES, ids=lambda p: p.name)
def test_a_committed_figure_is_at_most_the_cap_wide(png):
    with Image.open(png) as image:
        assert image.width <= style.MAX_WIDTH_PX, f"{png.name}: {image.width} px wide"


def test_the_cap_is_a_notebooks_width():
    assert style.MAX_WIDTH_PX <= 1200 and style.MIN_FONT_PT >= 9


def test_the_style_sets_no_font_under_the_smallest():
    sizes = {k: v for k, v in style.STYLE.items() if k.endswith(("size", "fontsize"))}
    assert {"font.size", "xtick.labelsize", "ytick.labelsize", "legend.fontsize"} <= set(sizes)
    small = {k: v for k, v in sizes.items() if float(v) < style.MIN_FONT_PT}
    assert not small, small


def literal_font_sizes(source: str) -> list[float]:
    """Every ``fontsize=<number>`` (and ``size=``) keyword of a call in ``source``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call):
            for kw in node.keywords:
                if kw.arg in ("fontsize", "size") and isinstance(kw.value, ast.Constant):
                    if isinstance(kw.value.value, int | float):
                        found.append(float(kw.value.value))
    return found


def test_literal_font_sizes_are_found():
    assert literal_font_sizes("ax.text(0, 0, 'a', fontsize=8)\nf(size=12)") == [8.0, 12.0]


@pytest.mark.parametrize("module", REPORTING, ids=lambda p: p.name)
def test_no_figure_code_sets_a_font_under_the_smallest(module):
    small = [s for s in literal_font_sizes(module.read_text()) if s < style.MIN_FONT_PT]
    assert not small, f"{module.name} sets fonts of {small} pt"


def test_a_figure_saved_wider_than_the_cap_is_narrowed(tmp_path):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(13, 2))  # about 12 in once cropped: 1300 px at 110 dpi
    ax.set_xlabel("x (m)")
    style.save_figure(fig, tmp_path / "wide.png")
    plt.close(fig)
    with Image.open(tmp_path / "wide.png") as image:
        assert style.MAX_WIDTH_PX - 60 < image.width <= style.MAX_WIDTH_PX
