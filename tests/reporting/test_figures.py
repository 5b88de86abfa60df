"""The project's one figure style: fonts of at least 9 pt, figures at most 2000 px wide,
legends with only what is drawn, Fig. 1's episode with both outcomes."""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from PIL import Image

from traversa.reporting import (
    generalization_figures,
    grid_figures,
    learning_figures,
    perception_figures,
    sim_to_real_figures,
    style,
    wander_figures,
)


@pytest.fixture(autouse=True)
def _figure_style():
    """The figures of these tests are drawn in the notebooks' style."""
    with style.figure_style():
        yield


def test_the_style_applies_inside_its_context():
    for key, value in style.STYLE.items():
        if key != "axes.prop_cycle":
            assert plt.rcParams[key] == value, key
    sizes = ("font.size", "xtick.labelsize", "ytick.labelsize", "legend.fontsize")
    assert min(plt.rcParams[k] for k in sizes) >= style.MIN_FONT_PT
    assert pd.get_option("display.width") == style.TABLE_STYLE["display.width"]


def test_importing_the_reporting_modules_sets_no_option():
    """The style is a context (or a notebook's explicit ``use_style()``), never a side
    effect of an import."""
    import subprocess
    import sys

    code = (
        "import matplotlib as mpl, pandas as pd, pkgutil, importlib\n"
        "before = (dict(mpl.rcParams), pd.get_option('display.width'))\n"
        "import traversa.reporting as r\n"
        "for m in pkgutil.iter_modules(r.__path__):\n"
        "    importlib.import_module('traversa.reporting.' + m.name)\n"
        "after = (dict(mpl.rcParams), pd.get_option('display.width'))\n"
        "assert before == after, 'an import set a global option'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_a_wide_figure_is_saved_within_the_width_cap(tmp_path):
    big = {k: 16 for k in ("font.size", "axes.labelsize", "xtick.labelsize", "ytick.labelsize")}
    with plt.rc_context(big):  # large enough to read at the capped dpi (about 60)
        fig, ax = plt.subplots(figsize=(19, 3))
        ax.plot([0, 1], [0, 1])
        ax.set_xlabel("x (m)")
        style.save_figure(fig, tmp_path / "wide.png")
    with Image.open(tmp_path / "wide.png") as image:
        assert style.MAX_WIDTH_PX - 100 < image.width <= style.MAX_WIDTH_PX
    plt.close(fig)


def test_fig1_shows_an_episode_with_both_outcomes():
    labels = np.array([[0, 0, 0], [1, 1, 1], [1, 0, 1], [0, 1, 0]], dtype=bool)
    assert perception_figures.first_mixed_episode(labels) == 2
    assert perception_figures.first_mixed_episode(np.ones((3, 2), dtype=bool)) == 0


def test_bin_maps_in_degrees_with_no_normal_masked():
    centres = np.array([-45.0, 0.0, 45.0])
    shown = perception_figures.bin_map_deg(np.array([[0, 1], [2, 3]]), centres)
    assert shown[0, 0] == -45.0 and shown[1, 0] == 45.0
    assert shown.mask.tolist() == [[False, False], [False, True]]


def test_ablation_labels_read():
    assert learning_figures.ablation_label("relieff_selected", "linear_svc") == (
        "ReliefF-selected features, linear SVM"
    )
    assert learning_figures.ablation_label("all_features", "rbf_svc") == "all features, RBF SVM"


def test_the_ablation_plot_spans_its_data_with_the_majority_line():
    index = pd.MultiIndex.from_tuples(
        [("all_features", "linear_svc"), ("relieff_selected", "random_forest")],
        names=["features", "classifier"],
    )
    table = pd.DataFrame({"forward": [90.0, 92.0], "mean": [90.0, 92.0]}, index=index)
    ax = learning_figures.plot_ablation(table, majority=0.86)
    low, high = ax.get_xlim()
    assert 80 < low < 86 and 95.1 < high <= 100  # two points apart show, 0 is not on it
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["ours", "paper", "majority answer"]
    assert style.smallest_font_pt(ax.figure) >= style.MIN_FONT_PT
    plt.close(ax.figure)


def test_the_majority_share_from_the_confusion_counts():
    summary = pd.DataFrame({"tn": [10, 80], "fp": [0, 0], "fn": [0, 0], "tp": [90, 20]})
    assert learning_figures.majority_share(summary) == pytest.approx(0.85)


def test_legends_list_only_the_shapes_drawn():
    handles = style.shape_handles(["sphere", "box", "sphere"])
    assert [h.get_label() for h in handles] == ["box", "sphere"]


def test_figures_keep_their_text_at_9_pt_or_more():
    stat = {"mean": 1.0, "std": 0.5}
    metrics = {
        name: dict.fromkeys(("distance_m", "stops", "pushes", "confirmed"), stat)
        for name in ("affordance", "oracle", "random")
    }
    balance = perception_figures.class_balance(
        np.array([[1, 0], [1, 1], [0, 1]], dtype=bool), ["left_20", "right_20"], [20, -20]
    )
    masks = [np.eye(3, dtype=bool), np.ones((3, 3), dtype=bool)]
    made = [
        wander_figures.plot_controller_comparison(metrics),
        perception_figures.plot_class_balance(balance).figure,
        grid_figures.plot_relevant_grids(masks, ["left_20", "right_20"], [20, -20]),
    ]
    for fig in made:
        assert style.smallest_font_pt(fig) >= style.MIN_FONT_PT
        plt.close(fig)
    comparison = made[0].axes[0]
    assert [t.get_text() for t in comparison.get_yticklabels()] == [
        "affordance",
        "oracle",
        "random",
    ]
    assert all(ax.get_xlabel() for ax in made[0].axes)  # every axis says what it counts


def _placements(distances, bearings, kind="box"):
    from traversa.experiments.sim_to_real import Placement

    return [Placement("fig6", kind, d, b, ()) for d in distances for b in bearings]


def test_fig6_shows_the_nearest_distances_at_the_ends_and_centre_of_the_bearings():
    placements = _placements([1.3, 0.5, 0.9, 0.7, 1.1], [-60, -40, -20, 0, 20, 40, 60])
    placements += _placements([0.2], [0], kind="sphere")  # another kind: not counted
    distances, bearings = sim_to_real_figures.fig6_selection(placements, ["box"])
    assert distances == [0.5, 0.7, 0.9]
    assert bearings == [-60, 0, 60]


def test_fig6_table_counts_the_wrong_runs_of_every_draw():
    rows = pd.DataFrame(
        {
            "kind": ["box"] * 4,
            "world": ["reality"] * 4,
            "distance_m": [0.5, 0.5, 0.5, 0.7],
            "bearing_deg": [0.0, 0.0, 0.0, 0.0],
            "repeat": [0, 1, 1, 0],
            "predicted": [True, True, False, False],
            "truth": [True, False, True, False],
        }
    )
    counts = sim_to_real_figures.fig6_wrong_counts(rows).set_index("distance_m")
    assert counts.loc[0.5, "runs"] == 3 and counts.loc[0.5, "wrong"] == 2
    assert counts.loc[0.7, "wrong"] == 0
    fig = sim_to_real_figures.plot_fig6_table(rows, ["reality"], ["box"])
    shown = [t.get_text() for t in fig.axes[0].texts]
    assert shown == ["0", "2"]  # far at the top: 0.7 m, then 0.5 m
    assert style.smallest_font_pt(fig) >= style.MIN_FONT_PT
    plt.close(fig)


def test_save_figure_refuses_text_that_reads_under_9_pt(tmp_path):
    """Read at 100% (``READ_DPI``), 9 pt saved at 110 dpi is 9.9 pt; at 90 dpi, 8.1 pt;
    8 pt at 110 dpi, 8.8 pt; a figure squeezed by the width cap reads smaller too."""
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.set_xlabel("x (m)", fontsize=9)
    style.save_figure(fig, tmp_path / "ok.png")
    with pytest.raises(ValueError, match=r"low\.png: .* 8\.1 pt at 90 dpi"):
        style.save_figure(fig, tmp_path / "low.png", dpi=90)
    ax.set_title("a note", fontsize=8)
    with pytest.raises(ValueError, match="small.png"):
        style.save_figure(fig, tmp_path / "small.png")
    plt.close(fig)
    wide, ax = plt.subplots(figsize=(40, 3))  # capped to 2000 px: about 49 dpi
    ax.set_xlabel("x (m)")
    with pytest.raises(ValueError, match="wide.png"):
        style.save_figure(wide, tmp_path / "wide.png")
    plt.close(wide)
    assert not (tmp_path / "low.png").exists() and not (tmp_path / "wide.png").exists()


def test_every_figure_function_is_saved_through_the_check():
    """Each figure-making function of the reporting package is called by a notebook, and
    notebooks write figures only through ``save_figure``: so the notebook tests put every
    figure through its text-size check."""
    import inspect
    import json
    from pathlib import Path

    from traversa.reporting import curiosity_verdict

    notebooks = sorted((Path(__file__).parents[2] / "notebooks").glob("*.ipynb"))
    code = "\n".join(
        "".join(cell["source"])
        for notebook in notebooks
        for cell in json.loads(notebook.read_text())["cells"]
        if cell["cell_type"] == "code"
    )
    makers = {
        name: inspect.getsource(f)
        for module in (
            perception_figures,
            learning_figures,
            grid_figures,
            generalization_figures,
            sim_to_real_figures,
            wander_figures,
            curiosity_verdict,
        )
        for name, f in inspect.getmembers(module, inspect.isfunction)
        if name.startswith("plot_") and f.__module__ == module.__name__
    }
    assert len(makers) > 15

    def drawn(name):  # by a notebook, or as a panel of a figure another maker draws
        return f".{name}(" in code or any(
            f"{name}(" in source.split("\n", 1)[1]
            for other, source in makers.items()
            if other != name
        )

    assert not [name for name in makers if not drawn(name)], "not drawn by a notebook"
    assert ".savefig(" not in code and "save_figure(" in code


def test_the_real_scan_table_folds_formats_that_read_alike():
    table = pd.DataFrame(
        {
            "placement": [0, 0, 1, 1],
            "label": ["a", "a", "b", "b"],
            "kind": ["box"] * 4,
            "format": ["uos .3d", ".npy"] * 2,
            "points": [10, 10, 12, 12],
            "height_error_mm": [0.01, 0.01, 0.02, 0.02],
        }
    )
    view = sim_to_real_figures.real_scan_view(table)
    assert view.index.tolist() == ["a", "b"]
    assert view["formats_read_alike"].tolist() == [2, 2] and view["points"].tolist() == [10, 12]
    table.loc[3, "points"] = 13  # one format reads otherwise: every format shown
    assert len(sim_to_real_figures.real_scan_view(table)) == 4


def test_the_accuracy_figure_has_a_panel_per_group():
    table = pd.DataFrame(
        {
            "group": ["fig6", "fig6", "office", "office"],
            "kind": ["all"] * 4,
            "world": ["training", "reality"] * 2,
            "action": ["forward"] * 4,
            "accuracy": [0.9, 0.8, 0.7, 0.6],
        }
    )
    fig = sim_to_real_figures.plot_accuracy_by_group(table)
    assert [ax.get_title() for ax in fig.axes] == [
        "fig6: accuracy per action",
        "office: accuracy per action",
    ]
    heights = [sorted(round(p.get_height(), 2) for p in ax.patches) for ax in fig.axes]
    assert heights == [[0.8, 0.9], [0.6, 0.7]]
    assert fig.axes[0].get_ylim()[0] > 0  # the axis spans the data, not 0-1
    plt.close(fig)


def test_the_accuracy_figure_draws_the_majority_answer_in_one_legend():
    table = pd.DataFrame(
        {
            "group": ["fig6", "fig6"],
            "kind": ["all"] * 2,
            "world": ["training", "reality"],
            "action": ["forward"] * 2,
            "accuracy": [0.9, 0.8],
            "afforded_share": [0.3, 0.4],
        }
    )
    fig = sim_to_real_figures.plot_accuracy_by_group(table, groups=("fig6",))
    (ax,) = fig.axes
    ticks = [c for c in ax.collections if len(c.get_segments()) == 1]
    assert sorted(c.get_segments()[0][0][1] for c in ticks) == pytest.approx([0.6, 0.7])
    assert ax.get_legend() is None  # the figure's legend, below the panels, holds every entry
    assert [t.get_text() for t in fig.legends[0].get_texts()] == [
        "majority answer",
        "training",
        "reality",
    ]
    plt.close(fig)


def test_error_bars_stop_at_0():
    errors = wander_figures.clipped_errors([5.5, 0.0, 40.0], [6.0, 1.0, 2.0])
    assert errors.tolist() == [[5.5, 0.0, 2.0], [6.0, 1.0, 2.0]]


def _scan(first_hit_row: int, last_hit_row: int, shape=(360, 360), max_range=4.0):
    """A range image of misses with hits (1.5 m) on rows first..last, NaN in a corner."""
    image = np.full(shape, max_range, np.float32)
    image[first_hit_row : last_hit_row + 1, 100:200] = 1.5
    image[0, 0] = np.nan
    return image


def test_hit_rows_spans_the_rows_with_hits_of_every_image():
    rows = sim_to_real_figures.hit_rows([_scan(200, 300), _scan(190, 280)], 4.0)
    assert rows == slice(190, 301)
    assert sim_to_real_figures.hit_rows([np.full((5, 5), 4.0)], 4.0) == slice(
        None
    )  # no hit: all rows


def test_real_scans_panels_are_cropped_to_the_rows_with_hits(tmp_path):
    images = {
        3: {"level scan": _scan(200, 300), "real": _scan(210, 330)},
        7: {"level scan": _scan(220, 300), "real": _scan(205, 300)},
    }
    fig = sim_to_real_figures.plot_real_scans(images, {3: "box", 7: "sphere"}, 4.0)
    shown = [ax.get_images()[0].get_array() for ax in fig.axes if ax.get_images()]
    assert len(shown) == 4
    assert all(a.shape == (131, 360) for a in shown)  # rows 200 to 330
    np.testing.assert_array_equal(shown[1], images[3]["real"][200:331])
    width, height = fig.get_size_inches()
    assert height < width  # two rows of short panels, not two rows of squares
    style.save_figure(fig, tmp_path / "real_scans.png")  # every font reads >= 9 pt
    plt.close(fig)


def test_the_noise_sentence_says_what_the_ablation_shows():
    def table(noise):
        return pd.DataFrame(
            {
                "profile": ["all", "range noise only", "downscale only"],
                "accuracy": [0.9469, noise, 0.9755],
            }
        )

    assert "the noise alone costs nothing" in sim_to_real_figures.noise_cost_sentence(table(0.9755))
    assert "costs 2.0 points" in sim_to_real_figures.noise_cost_sentence(table(0.9555))
