"""Issue 25's classes of bad input, one plain test each, through the command line: a clear
one-line error naming the file and exit status 2, never a traceback or a silent answer."""

import fcntl
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import PARAMS_YAML, TINY_PARAMS, write_params
from traversa.cli import EXIT_BROKEN_PIPE, main
from traversa.perception.clouds.cloud_formats import write_pcd
from traversa.storage.atomic import atomic_write, folder_lock

SCENE = {"objects": [{"shape": "box", "size": 0.3, "x": 1.5, "y": 0.0}]}


def cli(capsys, *args):
    """Exit status and the lines of stderr of ``traversa *args``, in this process."""
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err.strip().splitlines()


def refused(capsys, *args, names, says):
    """``traversa *args`` ends in exit 2 and one line that names ``names`` and says ``says``."""
    code, out, err = cli(capsys, *args)
    assert code == 2, err
    assert len(err) == 1, err
    assert err[0].startswith("traversa: error: ") and str(names) in err[0], err[0]
    assert says in err[0], err[0]
    assert out == ""
    return err[0]


@pytest.fixture
def image(tmp_path):
    """A valid range image for predict: every model file test reaches the models."""
    path = tmp_path / "far.npy"
    np.save(path, np.full((360, 360), 4.0, dtype=np.float32))
    return path


def scene_run(tmp_path, text: bytes | str, name="scene.json"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return ("scene", "run", path, "--params", PARAMS_YAML), path


# -- text that is not UTF-8 -------------------------------------------------------------


def test_a_scene_that_is_not_utf8(tmp_path, capsys):
    args, path = scene_run(tmp_path, b'{"objects": [\xff]}')
    refused(capsys, *args, names=path, says="not UTF-8 text (byte 0xff at offset 13)")


def test_a_params_file_that_is_not_utf8(tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_bytes(PARAMS_YAML.read_bytes() + b"# caf\xe9\n")
    args, _ = scene_run(tmp_path, json.dumps(SCENE))
    refused(capsys, *args[:3], "--params", params, names=params, says="not UTF-8 text")


def test_a_models_file_that_is_not_utf8(tmp_path, capsys, image, model_file):
    bad = tmp_path / "models.json"
    bad.write_bytes(model_file.read_bytes().replace(b'"forward"', b'"forw\xffrd"'))
    refused(capsys, "predict", image, "--models", bad, names=bad, says="not UTF-8 text")


def test_a_meta_json_that_is_not_utf8(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    data = tmp_path / "data"
    data.mkdir()
    (data / "meta.json").write_bytes(b'{"n_episodes": "\xff"}')
    refused(capsys, "learn", "--params", PARAMS_YAML, "--data", data, names=data, says="UTF-8")


# -- documents that parse but are not what they claim --------------------------------


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("[" * 100_000 + "]" * 100_000, "nested too deep"),
        ('{"objects": ' + "[" * 70 + "]" * 70 + "}", "nested deeper than 64 levels"),
        ('{"objects": [{"shape": "box", "size": 0.3, "x": 1%s, "y": 0}]}' % ("0" * 400), "401 digits"),
        ('{"objects": [{"shape": "box", "size": 0.3, "x": 1%s, "y": 0}]}' % ("0" * 5000), "5001 digits"),
        ('{"objects": [{"shape": "box", "size": 0.3, "x": 1.5, "y": 0}], "objects": []}', "key 'objects' given twice"),
        ('{"objects": [{"shape": "box", "size": NaN, "x": 1.5, "y": 0}]}', "NaN is not a number"),
    ],
    ids=["deep", "depth65", "int401", "int5001", "duplicate", "nan"],
)  # fmt: skip
def test_a_scene_that_parses_but_is_not_a_scene(tmp_path, capsys, text, says):
    args, path = scene_run(tmp_path, text)
    refused(capsys, *args, names=path, says=says)


@pytest.mark.parametrize(
    ("meta", "says"),
    [
        ([], "expected a JSON object, got []"),
        ({"format_version": 1, "fingerprint": "x", "actions": ["forward"]}, "'n_episodes' missing"),
        (
            {"format_version": 1, "fingerprint": "x", "n_episodes": 2, "actions": ["forward"], "headings_deg": []},
            "'headings_deg' must be one number per action",
        ),
    ],
    ids=["list", "no_n_episodes", "headings"],
)  # fmt: skip
def test_a_meta_json_that_is_not_a_dataset(tmp_path, capsys, monkeypatch, meta, says):
    monkeypatch.chdir(tmp_path)
    data = tmp_path / "data"
    data.mkdir()
    (data / "meta.json").write_text(json.dumps(meta))
    refused(capsys, "learn", "--params", PARAMS_YAML, "--data", data, names=data, says=says)


# -- headers that promise more than the file holds -------------------------------------


def test_an_npy_header_promising_10_to_the_12_rows(tmp_path, capsys, model_file):
    path = tmp_path / "big.npy"
    header = {"descr": "<f8", "fortran_order": False, "shape": (10**12, 3)}
    with open(path, "wb") as f:
        np.lib.format.write_array_header_1_0(f, header)
        f.write(b"\0" * 1000)
    line = refused(capsys, "predict", path, "--models", model_file, names=path, says="promises")
    assert "the file holds 1000 bytes of data" in line


def test_a_ply_promising_10_to_the_12_vertices(tmp_path, capsys, model_file):
    path = tmp_path / "big.ply"
    header = "ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\n"
    path.write_bytes((header + "property float y\nproperty float z\nend_header\n1 2 3\n").encode())
    refused(capsys, "predict", path, "--models", model_file, names=path, says="1000000000000 rows")


def test_a_ply_promising_more_rows_than_its_bytes(tmp_path, capsys, model_file):
    path = tmp_path / "short.ply"
    header = "ply\nformat binary_little_endian 1.0\nelement vertex 1000\n"
    props = "property double x\nproperty double y\nproperty double z\nend_header\n"
    path.write_bytes((header + props).encode() + b"\0" * 240)
    refused(capsys, "predict", path, "--models", model_file, names=path, says="need at least 24000")


@pytest.mark.parametrize("binary", [False, True])
@pytest.mark.parametrize(("header_n", "held"), [(100, 51282), (200, 100)])
def test_a_pcd_whose_points_differ_from_its_header(
    tmp_path, capsys, model_file, binary, header_n, held
):
    """More data than POINTS was silently ignored; less is truncation: both refused."""
    path = tmp_path / "cloud.pcd"
    write_pcd(path, np.random.default_rng(0).random((held, 3)) + [1, 0, 0], binary=binary)
    text = path.read_bytes()
    for key in (b"POINTS", b"WIDTH"):
        text = text.replace(b"%s %d\n" % (key, held), b"%s %d\n" % (key, header_n))
    path.write_bytes(text)
    says = "point lines, its header says POINTS" if not binary else f"POINTS {header_n}"
    says = f"truncated: {header_n} points need" if binary and held < header_n else says
    refused(capsys, "predict", path, "--models", model_file, names=path, says=says)


def test_a_uos_scan_of_one_line_of_a_million_numbers(tmp_path, capsys, model_file):
    path = tmp_path / "line.3d"
    path.write_bytes(b" ".join([b"12.5"] * 1_000_000) + b"\n")
    start = time.perf_counter()
    refused(capsys, "predict", path, "--models", model_file, names=path, says="uos line 1")
    assert time.perf_counter() - start < 5.0


def test_a_uos_line_of_twenty_numbers(tmp_path, capsys, model_file):
    path = tmp_path / "wide.3d"
    path.write_text(" ".join(["12.5"] * 20) + "\n")
    refused(capsys, "predict", path, "--models", model_file, names=path, says="20 values a line")


# -- model files that are wrong but were used ------------------------------------------


def _mutated_models(tmp_path, model_file, change) -> Path:
    document = json.loads(model_file.read_text())
    change(document)
    path = tmp_path / "models.json"
    path.write_text(json.dumps(document))
    return path


def _index(document, value):
    document["actions"][0]["feature_indices"] = [value]


@pytest.mark.parametrize(
    ("change", "says"),
    [
        (lambda d: d.update(actions=d["actions"][:2]), "models for actions ['forward', 'left_20'], the parameters' actions are"),
        (lambda d: d["actions"][1].update(name="left_twenty"), "'left_twenty'"),
        (lambda d: d["actions"][1].update(heading_deg=25.0), "action 'left_20' has heading 25 deg"),
        (lambda d: _index(d, 5.0), "feature_indices[0] is 5.0, not an integer"),
        (lambda d: _index(d, 10**20), "feature_indices[0] = 100000000000000000000 is outside"),
        (lambda d: _index(d, 10**30), "an integer of 31 digits"),
        (lambda d: d.update(n_features=d["n_features"] + 1), "the parameters' feature layout has"),
    ],
    ids=["two_actions", "renamed", "heading", "float_index", "index_1e20", "index_1e30", "n_features"],
)  # fmt: skip
def test_a_models_file_that_does_not_fit_the_parameters(
    tmp_path, capsys, image, model_file, change, says
):
    path = _mutated_models(tmp_path, model_file, change)
    refused(capsys, "predict", image, "--models", path, names=path, says=says)


# -- output targets checked before the work --------------------------------------------


def test_record_targets_that_cannot_be_written(tmp_path, capsys):
    args, _ = scene_run(tmp_path, json.dumps(SCENE))
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for target, says in [
        (blocker / "run.rrd", "is a file, not a folder"),
        (tmp_path, "it is a folder"),
        (Path("/proc/traversa.rrd"), "/proc"),
    ]:
        refused(capsys, *args, "--record", target, names=f"--record {target}", says=says)


def test_a_recording_onto_its_own_scene_is_refused(tmp_path, capsys):
    args, path = scene_run(tmp_path, json.dumps(SCENE))
    refused(capsys, *args, "--record", path, names=f"--record {path}", says="is also an input")
    assert json.loads(path.read_text()) == SCENE


def test_generate_out_naming_a_file(tmp_path, capsys):
    out = tmp_path / "episodes.txt"
    out.write_text("keep me")
    args = ("generate", "--params", TINY_PARAMS, "--out", out, "--quiet")
    refused(capsys, *args, names=f"--out {out}", says="cannot write a folder there (it is a file)")
    assert out.read_text() == "keep me"


def test_learn_with_a_models_path_that_cannot_be_written(tmp_path, capsys):
    params = write_params(
        tmp_path / "params.yaml", "learning:\n  models_path: /proc/traversa/affordances.json\n"
    )
    refused(capsys, "learn", "--params", params, names="learning.models_path", says="/proc")


def test_timings_under_proc_as_root_are_refused(tmp_path, capsys):
    """``os.access`` says yes to root under /proc; a trial file says no."""
    target = "/proc/times.json"
    args = ("learn", "--params", TINY_PARAMS, "--timings", target)
    refused(capsys, *args, names=f"--timings {target}", says="cannot write a file there")


def test_writing_through_a_symlink_replaces_its_target(tmp_path):
    target, link = tmp_path / "real.json", tmp_path / "link.json"
    target.write_text("old")
    link.symlink_to(target)
    atomic_write(link, lambda tmp: tmp.write_text("new"))
    assert link.is_symlink() and target.read_text() == "new"


def test_two_generate_runs_into_one_folder(tmp_path, capsys):
    out = tmp_path / "episodes"
    with folder_lock(out):
        args = ("generate", "--params", TINY_PARAMS, "--out", out, "--quiet")
        refused(capsys, *args, names=out, says="in use by another `traversa generate`")
    # Released with its holder: the folder can be locked again.
    fd = os.open(out, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    os.close(fd)


# -- the environment -------------------------------------------------------------------


def test_a_closed_stdout_pipe_exits_quietly(tmp_path, model_file, image):
    """`traversa predict ... | head -1`: the reader leaves before the output is written."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "traversa.cli", "predict", str(image), "--models", str(model_file)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=Path(__file__).parent.parent,
    )
    proc.stdout.close()  # before the child has finished importing: its first write fails
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == EXIT_BROKEN_PIPE
    assert err == b""


def test_a_read_only_install_without_a_writable_home_imports_the_compiled_modules(tmp_path):
    """numba's cache=True needs a writable cache folder even when the cache is built."""
    install = tmp_path / "site"
    shutil.copytree(
        Path(__file__).parent.parent / "traversa",
        install / "traversa",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    # As root nothing is read-only; a file where a folder must be is unwritable to all.
    for package in ("perception", "learning"):
        (install / "traversa" / package / "__pycache__").write_text("")
    (tmp_path / "home").write_text("")
    code = (
        "import os, traversa.perception.plane_fit, traversa.learning.relieff;"
        " print(os.environ['NUMBA_CACHE_DIR'])"
    )
    env = {
        **{k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "XDG_"))},
        "HOME": str(tmp_path / "home" / "user"),
        "PYTHONPATH": str(install),
        "PYTHONDONTWRITEBYTECODE": "1",
    }
    run = [sys.executable, "-c", code]
    proc = subprocess.run(run, env=env, capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert Path(proc.stdout.strip()).is_absolute()
    # Without it numba refuses: the test can fail.
    env["NUMBA_CACHE_DIR"] = ""
    proc = subprocess.run(run, env=env, capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode != 0 and "no locator available" in proc.stderr


# -- resource bombs and unbounded messages ---------------------------------------------


def test_a_yaml_alias_bomb_is_refused_at_once(tmp_path, capsys):
    levels = ["&a0 [" + ", ".join(["lol"] * 9) + "]"]
    levels += [f"&a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]" for k in range(1, 12)]
    text, replaced = re.subn(
        r"(?m)^  n_episodes: \d+", f"  n_episodes: [{', '.join(levels)}]", PARAMS_YAML.read_text()
    )
    assert replaced  # whatever the value params.yaml holds
    params = tmp_path / "params.yaml"
    params.write_text(text)
    args, _ = scene_run(tmp_path, json.dumps(SCENE))
    start = time.perf_counter()
    line = refused(capsys, *args[:3], "--params", params, names=params, says="a YAML alias (*a0)")
    assert time.perf_counter() - start < 5.0 and len(line) < 300


def test_messages_never_print_a_whole_value(tmp_path, capsys):
    params = write_params(tmp_path / "params.yaml", f"features:\n  normals: {'x' * 10_000}\n")
    args, _ = scene_run(tmp_path, json.dumps(SCENE))
    line = refused(capsys, *args[:3], "--params", params, names=params, says="features.normals")
    assert "xxx..." in line and len(line) < len(str(params)) + 250
    args, path = scene_run(tmp_path, json.dumps({"objects": [{"shape": "y" * 10_000}]}), "s.json")
    line = refused(capsys, *args, names=path, says="is not one of")
    assert len(line) < len(str(path)) + 250


def test_a_cloud_point_beyond_any_scanner_is_refused(tmp_path, capsys, model_file):
    """Found by the fuzz tests: a damaged coordinate of 1e200 overflowed when squared, and
    numpy's warning reached stderr beside the answer."""
    path = tmp_path / "far.npy"
    np.save(path, np.array([[1.0, 0.0, 0.0], [1e200, 0.0, 0.0]]))
    refused(capsys, "predict", path, "--models", model_file, names=path, says="1 of 2 points")
