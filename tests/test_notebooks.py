"""Every notebook runs under papermill with the tiny parameters and writes its outputs."""

import contextlib
import json
import re
import shutil
from pathlib import Path

import papermill
import pytest
from PIL import Image

from tests.conftest import TINY_PARAMS
from tests.helpers_recordings import read_entity_paths
from traversa.cli import main
from traversa.experiments import office
from traversa.experiments.episodes import generate
from traversa.reporting import claims
from traversa.reporting.claims_rules import VERDICTS
from traversa.reporting.style import MAX_WIDTH_PX

NOTEBOOKS = Path(__file__).parent.parent / "notebooks"

#: The numbers a notebook's markdown may write by hand: references, the paper's figures and
#: parameters. Any other number is a result, and a result is an output of code.
ALLOWED_NUMBERS = {
    # notebooks, sections, figures, Table I's cases
    *("01", "02", "03", "04", "05", "06", "07", "08", "0", "1", "2", "3", "4", "5", "6", "7", "15"),
    # the paper: perception (Sec. IV-A), protocol and results (Sec. V), the robot (Sec. III)
    *("360", "720", "30", "12", "18", "39", "35100", "90", "180", "64"),
    *("3000", "2000", "1000", "10", "40", "20", "93.0", "95.1", "100", "400", "1.1"),
    *("76.6", "81", "33"),
    # parameters: Table I's scenes and protocol (generalization), the push threshold (cm)
    *("54", "500"),
}


def markdown_numbers(text: str) -> set[str]:
    """The numbers in a markdown cell's text, code spans, link targets and file names left
    out (they name things, they do not state results)."""
    text = re.sub(r"`[^`]*`", " ", text)
    text = re.sub(r"\]\([^)]*\)", "]", text)
    text = re.sub(r"\b\w*\d\w*\.(?:png|csv|json|md|rrd|ipynb|py)\b", " ", text)
    return {n.lstrip("+-±") for n in re.findall(r"(?<![\w.])[-+±]?\d+(?:\.\d+)?", text)}


def test_markdown_states_no_results_by_hand():
    """Markdown cells write the paper's numbers and parameters only: every result is an
    output of code (or a markdown output written by code)."""
    found = {}
    for notebook in sorted(NOTEBOOKS.glob("*.ipynb")):
        for cell in json.loads(notebook.read_text())["cells"]:
            if cell["cell_type"] == "markdown":
                extra = markdown_numbers("".join(cell["source"])) - ALLOWED_NUMBERS
                if extra:
                    found.setdefault(notebook.name, set()).update(extra)
    assert not found, f"numbers typed by hand in markdown: {found}"


def test_markdown_numbers_are_found():
    text = "93.0-95.1% in `params.yaml: 0.9`, 87.3% here; see fig1_scene.png and [x](a/01.md)"
    assert markdown_numbers(text) == {"93.0", "95.1", "87.3"}


def assert_figures_fit(reports: Path) -> None:
    """Every figure a notebook wrote is at most ``MAX_WIDTH_PX`` wide."""
    for png in sorted((reports / "figures").glob("*.png")):
        with Image.open(png) as image:
            assert image.width <= MAX_WIDTH_PX, f"{png.name} is {image.width} px wide"


@pytest.fixture(scope="module")
def workspace(tmp_path_factory, tiny_params):
    """A folder laid out like the repository, with the tiny dataset generated."""
    root = tmp_path_factory.mktemp("workspace")
    shutil.copy(TINY_PARAMS, root / "params.yaml")
    shutil.copy(NOTEBOOKS.parent / claims.CLAIMS_FILE, root / claims.CLAIMS_FILE)
    (root / "dvc.yaml").write_text("stages: {}\n")
    generate(tiny_params, out_dir=root / tiny_params.episodes.out_dir, workers=1, progress=False)
    with contextlib.chdir(root):  # the CLI's paths are relative to where it runs
        assert main(["learn", "--params", "params.yaml"]) == 0
        assert main(["sweep", "--params", "params.yaml", "--quiet"]) == 0
        experience = ["--params", "params.yaml", "--section", "experience"]
        assert main(["generate", *experience, "--quiet"]) == 0
        assert main(["learn", *experience]) == 0
        assert main(["study", "--params", "params.yaml", "--quiet"]) == 0
        times = ["--timings", "reports/metrics/missing_data_times.json"]
        assert main(["missing", "--params", "params.yaml", "--quiet", *times]) == 0
    return root


def result_beside_the_paper(executed) -> str:
    """The markdown output of an executed notebook's last cell: its section's ledger rows,
    which also replaced the table its top cell showed."""
    cells = json.loads(Path(executed).read_text())["cells"]
    shown = [
        [
            "".join(o["data"]["text/markdown"])
            for o in cell.get("outputs", [])
            if "text/markdown" in o.get("data", {})
        ]
        for cell in (cells[-1], next(c for c in cells if c.get("id", "").endswith("-top")))
    ]
    assert shown[0], "the last cell shows no markdown"
    text = shown[0][0]
    assert shown[1] == [text], "the top's ledger rows are not the end's"
    assert text.startswith(claims.HEADER)
    verdicts = [line.split(" | ")[-1] for line in text.splitlines()[2:]]
    assert verdicts and all(v.startswith(tuple(f"**{v}**" for v in VERDICTS)) for v in verdicts)
    return text


def execute(name, root, **parameters):
    out = root / "reports" / name
    out.parent.mkdir(parents=True, exist_ok=True)
    papermill.execute_notebook(
        str(NOTEBOOKS / name),
        str(out),
        parameters={"params_path": "params.yaml", "reports_dir": "reports", **parameters},
        kernel_name="python3",
        cwd=str(root),
        progress_bar=False,
    )
    assert_figures_fit(root / "reports")
    assert_outputs_short(out)
    return out


def assert_outputs_short(executed: Path, max_lines: int = 25) -> None:
    """No output of an executed notebook runs longer than ``max_lines`` lines of text."""
    for i, cell in enumerate(json.loads(executed.read_text())["cells"]):
        for output in cell.get("outputs", []):
            text = output.get("text") or output.get("data", {}).get("text/plain", "")
            lines = "".join(text).splitlines()
            assert len(lines) <= max_lines, f"{executed.name} cell {i}: {len(lines)} lines"


def test_01_perception(workspace):
    executed = execute("01_perception.ipynb", workspace)
    verdict = result_beside_the_paper(executed)
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "class_balance.json").read_text())
    assert f"| {metrics['n_features']} |" in verdict  # written from the metrics, not typed
    assert metrics["episode"] >= 0
    for figure in ("fig1_scene.png", "fig2_perception.png", "class_balance.png"):
        assert (reports / "figures" / figure).stat().st_size > 5_000
    metrics = json.loads((reports / "metrics" / "class_balance.json").read_text())
    assert metrics["replay_exact"] is True
    assert set(metrics["afforded_share"]) >= {"forward", "left_60", "right_60"}
    assert (reports / "recordings" / "01_episode.rrd").stat().st_size > 10_000


def test_02_learning(workspace):
    executed = execute("02_learning.ipynb", workspace)
    verdict = result_beside_the_paper(executed)
    assert verdict.count("\n") >= 3
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "learning.json").read_text())
    assert [a["action"] for a in metrics["actions"]][:3] == ["forward", "left_20", "right_20"]
    best = max(a["test_accuracy"] for a in metrics["actions"])
    assert f"{100 * best:.1f}%" in verdict  # written from the metrics, not typed
    for action in metrics["actions"]:
        assert 0.0 <= action["test_accuracy"] <= 1.0
        assert set(action["spread"]["test_accuracy"]) == {"mean", "std"}
    for figure in ("search_curves.png", "learning_curve.png", "ablation.png"):
        assert (reports / "figures" / figure).stat().st_size > 5_000
    # No table holds a time: a re-run writes the same bytes.
    for table in ("learning_ablation.csv", "learning_curve.csv"):
        header = (reports / "tables" / table).read_text().splitlines()[0].split(",")
        assert not {"seconds", "fit_s"} & set(header), table
    assert [row["distance_max_m"] for row in metrics["scene_sweep"]] == [1.0, 1.6]
    assert (reports / "figures" / "scene_sweep.png").stat().st_size > 5_000
    for action in metrics["actions"]:
        assert 0.0 <= action["label_flip_rate"] <= 1.0
        assert 0.0 <= action["scene_classifier_accuracy"] <= 1.0


def test_03_relevant_grids(workspace):
    executed = execute("03_relevant_grids.ipynb", workspace)
    verdict = result_beside_the_paper(executed)
    assert verdict.count("\n") >= 3
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "relevant_grids.json").read_text())
    assert len(metrics["actions"]) == 7
    compactness = metrics["compactness"]
    assert set(compactness["per_action"]) == {a["action"] for a in metrics["actions"]}
    assert set(compactness["mean_components"]) == {"four_connected", "eight_connected"}
    phi_theta = metrics["phi_theta"]
    assert phi_theta["grids"] == 25 and 0 <= phi_theta["grids_with_theta"] <= 25
    assert "phi_share_where_theta_exists" in phi_theta and "phi_share_raw" in phi_theta
    assert (reports / "figures" / "fig4_relevant_grids.png").stat().st_size > 5_000


def test_05_generalization(workspace, tiny_params):
    from traversa.experiments.single_object import generate_all

    generate_all(tiny_params, root=workspace, progress=False)
    executed = execute("05_generalization.ipynb", workspace)
    verdict = result_beside_the_paper(executed)
    assert verdict.count("\n") >= 3
    reports = workspace / "reports"
    table = (reports / "table1.csv").read_text().splitlines()
    assert table[0] == "case,trained_on,box,sphere,cylinder_upright,cylinder_lying"
    assert len(table) == 16
    assert "(94.7)" in (reports / "table1.md").read_text()
    metrics = json.loads((reports / "metrics" / "generalization.json").read_text())
    assert [c["case"] for c in metrics["cases"]] == list(range(1, 16))
    for figure in ("table1_heatmap.png", "table1_scenes.png"):
        assert (reports / "figures" / figure).stat().st_size > 5_000


def test_06_sim_to_real(workspace, tiny_params):
    executed = execute("06_sim_to_real.ipynb", workspace)
    verdict = result_beside_the_paper(executed)
    assert verdict.count("\n") >= 3
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "sim_to_real.json").read_text())
    assert f"{100 * metrics['fig6']['reality']['accuracy']:.1f}%" in verdict
    assert 0.0 <= metrics["fig6"]["reality"]["majority"] <= 1.0
    assert metrics["recording_replays_experiment"] is True
    for group in ("fig6", "office"):
        for world in ("training", "reality"):
            assert 0.0 <= metrics[group][world]["accuracy"] <= 1.0
    assert set(metrics["fig6"]["reality"]["by_kind"]) == {"box"}
    assert "all" in metrics["ablation_accuracy"]
    assert set(metrics["range_noise_flipped_share"]) >= {"forward", "left_60"}
    table = (reports / "tables" / "sim_to_real.csv").read_text().splitlines()
    assert table[0].startswith("world,group,kind,action,n,accuracy")
    figures = ("fig6_sim_to_real.png", "fig6_placements.png", "sim_to_real_office.png")
    for figure in (*figures, "sim_to_real_accuracy.png"):
        assert (reports / "figures" / figure).stat().st_size > 5_000
    assert set(metrics["office_afforded_share_in_physics"]) >= {"training/trash_bin"}
    # One action in play per office placement (tiny: bearing 0, so forward), scored apart.
    in_play = metrics["office"]["reality"]["in_play"]
    objects = len(office.OFFICE_OBJECTS) * len(tiny_params.sim_to_real.office_distances_m)
    assert in_play["n"] == objects * tiny_params.sim_to_real.repeats
    assert set(in_play) == {"n", "scenes_only", "deployed"}
    assert in_play["scenes_only"]["majority"] == max(
        in_play["scenes_only"]["afforded_share"], 1 - in_play["scenes_only"]["afforded_share"]
    )
    recording = reports / "recordings" / "06_sim_to_real.rrd"
    assert {"/world/predictions", "/world/cloud"} <= set(read_entity_paths(recording))
    # The perception study's table, with the pipeline's own perception marked once.
    study = metrics["perception_study"]
    assert study["default"]["variant"] == "plane 4 cm"
    assert {(r["variant"], r["train_noise_m"]) for r in study["variants"]} == {
        (v, n) for v in ("central", "plane 4 cm") for n in (0.0, 0.01)
    }
    assert study["default"] in study["variants"]
    written = (reports / "tables" / "perception_study.csv").read_text().splitlines()
    assert written[0].startswith("default,variant,train_noise_m,test_accuracy")
    assert len(written) == 1 + 4
    # The deployed models scored on the same placements, beside the majority answer.
    deployed = {(r["world"], r["group"]): r for r in metrics["deployed"]}
    assert set(deployed) == {(w, g) for w in ("training", "reality") for g in ("fig6", "office")}
    assert all(0 <= r["deployed"] <= 1 and 0.5 <= r["majority"] <= 1 for r in deployed.values())
    # The missing-data study's tables and verdicts, written from its metrics.
    text = executed.read_text()
    assert "depth camera" in text and "dense answer or unknown" in text
    assert "| sparse clouds |" in text and "paper models" in text


def test_04_wandering(workspace):
    executed = execute("04_wandering.ipynb", workspace)
    verdict = result_beside_the_paper(executed)
    assert verdict.count("\n") >= 3
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "wandering.json").read_text())
    assert list(metrics["controllers"]) == ["affordance", "oracle", "obstacle_avoidance", "random"]
    for entry in metrics["controllers"].values():
        assert entry["actions"]["mean"] == 3.0 and set(entry["distance_m"]) == {"mean", "std"}
    assert metrics["room"]["n_objects"] == 6 and metrics["wandering"]["n_rooms"] == 2
    # The variants that take each deviation away (the controllers' module may run more).
    assert {"affordance_memoryless", "affordance_scenes_only", "affordance_as_paper"} <= set(
        metrics["variants"]
    )
    economy = json.loads((reports / "metrics" / "economy.json").read_text())
    # Timings of a tiny scan with one repeat on a shared machine are noise (a saving can come
    # out negative): the rays, counted, carry the check; the timings must only be there.
    assert economy["scan_time_saving"] < 1.0 and economy["feature_time_saving"] < 1.0
    assert economy["rays"]["full"] == 3600
    counted = economy["deterministic"]
    assert 0.0 < counted["per_request"]["ray_saving"] < 1.0
    assert counted["per_request"]["pixel_saving"] == counted["per_request"]["ray_saving"]
    assert counted["scan_rows"]["full"] == 60 and counted["decisions"] == 6
    assert 0.0 <= counted["scan_rows"]["per_decision_saving"] <= 1.0
    assert set(economy["decision_time"]) >= {"median_ms", "p99_ms", "share_over_30"}
    assert "decision_ms" not in economy["per_decision"]  # one decision time: the runs'
    assert economy["decision_time"]["decisions"] == 6
    assert economy["as_paper"]["decision_time"]["decisions"] == 6
    for per_decision in (economy["per_decision"], economy["as_paper"]["per_decision"]):
        assert per_decision["decisions"] == 6 and per_decision["requests_per_decision"] >= 1.0
    # The tiny episodes' models are constant (no features, no rays); the experienced are not.
    assert 0.0 < counted["per_decision"]["ray_saving"] < 1.0
    assert economy["as_paper"]["deterministic"]["per_decision"]["ray_saving"] == 1.0
    assert economy["as_paper"]["deterministic"]["scan_rows"]["per_decision_saving"] == 1.0
    added = [f"affordance_as_paper_plus_{n}" for n in ("experience", "margin", "veto", "turns")]
    assert set(added) <= set(metrics["variants"])
    for name in ("experience", "margin", "veto", "turns"):
        entry = metrics["deviations"][name]
        assert set(entry) == {"added_to_paper", "removed_from_deployed"}
        assert set(entry["added_to_paper"]) == {
            "stops", "distance_m", "stops_delta", "distance_delta_m"
        }  # fmt: skip
    decisions = (reports / "tables" / "decision_economy.csv").read_text().splitlines()
    assert len(decisions) == 1 + 12 and "full_scan_ms" in decisions[0]
    experience = json.loads((reports / "metrics" / "experience.json").read_text())
    assert experience["walks"]["states"] == 12
    assert set(experience["accuracy"]) == {
        f"{m}_on_{p}" for m in ("experienced", "scenes_only") for p in ("episodes", "walks")
    }
    for figure in ("fig5_wandering.png", "wandering_comparison.png"):
        assert (reports / "figures" / figure).stat().st_size > 5_000
    assert (reports / "recordings" / "04_wandering.rrd").stat().st_size > 10_000


def test_figures_within_the_width_cap(workspace):
    """Every figure the notebooks wrote under the tiny params (after the tests above ran
    them; on its own, notebook 01's) is at most ``MAX_WIDTH_PX`` wide."""
    reports = workspace / "reports"
    if not (reports / "figures").exists():
        execute("01_perception.ipynb", workspace)
    written = sorted((reports / "figures").glob("*.png"))
    assert written
    assert_figures_fit(reports)


def test_08_learning_while_wandering(workspace):
    with contextlib.chdir(workspace):
        assert main(["wander-learn", "--params", "params.yaml", "--quiet"]) == 0
    executed = execute("08_learning_while_wandering.ipynb", workspace)
    verdict = result_beside_the_paper(executed)
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "learning_while_wandering.json").read_text())
    assert "| C29 |" in verdict and "| C30 |" in verdict  # judged on the stage's metrics
    assert "not yet produced" not in verdict
    assert metrics["privileged"]["rounds"][-1]["labelled_states"] > 0
    assert (reports / "figures" / "learning_while_wandering.png").stat().st_size > 5_000
    assert (reports / "recordings" / "08_learning_while_wandering.rrd").stat().st_size > 10_000
