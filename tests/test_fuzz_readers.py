"""Every reader fuzzed (Hypothesis): random bytes, truncations and mutations of valid files,
extreme numbers, deep nesting. The property: a one-line TraversaError naming the file (exit
2 through the command line), or an answer; for a truncation of a file that says how much
it holds, the valid file's answer. Never another exception.

The budget is the profile of tests/conftest.py: ``ci`` by default, HYPOTHESIS_PROFILE=long
by hand. Shrunk examples found stay here as @example.
"""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tests.conftest import PARAMS_YAML, committed_params
from traversa.cli import main
from traversa.config import ConfigError, load_params
from traversa.errors import TraversaError, read_document
from traversa.learning.models import ModelError, ModelSet, load_models
from traversa.perception.clouds.cloud_formats import (
    read_point_cloud,
    write_pcd,
    write_ply,
    write_uos,
)
from traversa.perception.clouds.input_files import InputError, load_npy_array
from traversa.storage.dataset import DatasetError, _read_meta
from traversa.world.scene import SceneError, load_scene

#: Points ahead of the scanner (x forward, y left, z up, metres), a few of them: small files,
#: so that mutations often hit the header.
POINTS = np.random.default_rng(25).random((40, 3)) * [2.0, 2.0, 0.6] + [1.0, -1.0, -0.3]

CLOUDS = {
    "ascii.ply": lambda p: write_ply(p, POINTS, binary=False),
    "binary.ply": lambda p: write_ply(p, POINTS),
    "ascii.pcd": lambda p: write_pcd(p, POINTS, binary=False),
    "binary.pcd": lambda p: write_pcd(p, POINTS),
    "compressed.pcd": lambda p: write_pcd(p, POINTS, compressed=True),
    "scan.3d": lambda p: write_uos(p, POINTS),
    "cloud.npy": lambda p: np.save(p, POINTS),
}
#: Formats whose header (or size prefix) says how many points follow: a truncation is
#: refused, or is the whole file.
COUNTED = [name for name in CLOUDS if not name.endswith(".3d")]

SCENE = {
    "objects": [
        {"shape": "box", "size": 0.3, "x": 1.5, "y": 0.25, "yaw_deg": 10.0},
        {"shape": "cylinder_lying", "size": 0.2, "x": 1.0, "y": -0.6, "length": 0.4},
    ]
}

EXTREME_TEXT = [
    b"1e400",
    b"-1e400",
    b"1e-400",
    b"NaN",
    b"Infinity",
    b"-0",
    b"9" * 31,
    b"9" * 5001,
    b"18446744073709551617",
    b"0.1" + b"0" * 200,
    b"[" * 100,
    b"{" * 100,
    b"\xff",
    b"\x00",
    b"\n",
    b"-",
    b"",
]


@st.composite
def mutated(draw, valid: bytes) -> bytes:
    """``valid`` truncated, with a byte changed, a span deleted, repeated or replaced by
    junk or an extreme number."""
    n = len(valid)
    kind = draw(st.sampled_from(["truncate", "flip", "delete", "repeat", "insert", "extreme"]))
    i = draw(st.integers(0, n))
    j = draw(st.integers(i, min(n, i + 64)))
    if kind == "truncate":
        return valid[:i]
    if kind == "flip":
        return valid[:i] + bytes([draw(st.integers(0, 255))]) + valid[i + 1 :]
    if kind == "delete":
        return valid[:i] + valid[j:]
    if kind == "repeat":
        return valid[:j] + valid[i:j] * draw(st.integers(2, 50)) + valid[j:]
    junk = draw(st.binary(max_size=32)) if kind == "insert" else draw(st.sampled_from(EXTREME_TEXT))
    return valid[:i] + junk + valid[j:]


def assert_one_line(error: Exception, path: Path) -> None:
    assert isinstance(error, TraversaError), repr(error)
    text = str(error)
    assert "\n" not in text and str(path) in text, text
    assert len(text) < len(str(path)) + 600, text


def outcome(read, path: Path, error: type[TraversaError]):
    """``read(path)``, or None if it refused the file in one line naming it."""
    try:
        return read(path)
    except error as exc:
        assert_one_line(exc, path)
        return None


# -- JSON and YAML documents -------------------------------------------------------------


@given(data=st.binary(max_size=200))
@example(data=b"[" * 100_000)
@example(data=b'{"a": 1, "a": 2}')
@example(data=b"9" * 5001)
def test_json_of_random_bytes(tmp_path, data):
    path = tmp_path / "doc.json"
    path.write_bytes(data)
    outcome(lambda p: read_document(p, TraversaError), path, TraversaError)


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-(10**40), 10**40) | st.floats() | st.text(),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(), inner, max_size=4),
    max_leaves=20,
)


@given(value=JSON_VALUES)
def test_json_values_read_back_or_are_refused(tmp_path, value):
    """What json.dumps writes reads back equal, unless it holds what no file of ours does."""
    path = tmp_path / "doc.json"
    path.write_text(json.dumps(value))
    got = outcome(lambda p: read_document(p, TraversaError), path, TraversaError)
    if got is not None:
        assert json.dumps(got) == json.dumps(value)


@given(depth=st.integers(1, 200_000), syntax=st.sampled_from(["json", "yaml"]))
@example(depth=64, syntax="json")
@example(depth=65, syntax="yaml")
def test_deep_nesting(tmp_path, depth, syntax):
    path = tmp_path / f"doc.{syntax}"
    path.write_text("[" * depth + "]" * depth)
    got = outcome(lambda p: read_document(p, TraversaError, syntax), path, TraversaError)
    assert (got is not None) == (depth <= 64)


@given(data=st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
@example(data=b"a: &a [1]\nb: *a\n")
@example(data=b"a: 1\na: 2\n")
@example(data=b"a: 2001-13-45\n")
@example(data=b"? [1]\n: 2\n")
def test_yaml_of_random_bytes(tmp_path, data):
    path = tmp_path / "doc.yaml"
    path.write_bytes(data)
    outcome(lambda p: read_document(p, TraversaError, "yaml"), path, TraversaError)


# -- the project's documents -------------------------------------------------------------


@given(data=mutated(json.dumps(SCENE, indent=1).encode()))
def test_mutated_scenes(tmp_path, data):
    path = tmp_path / "scene.json"
    path.write_bytes(data)
    outcome(load_scene, path, SceneError)


EXTREMES = (
    st.integers(-(10**40), 10**40)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([0, -0.0, 1e-320, 5.0, 5.000000001, 10**30, 10**31])
)


@given(key=st.sampled_from(["size", "x", "y", "yaw_deg", "length"]), value=EXTREMES)
def test_scenes_with_extreme_numbers(tmp_path, key, value):
    scene = json.loads(json.dumps(SCENE))
    scene["objects"][1][key] = value
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene))
    got = outcome(load_scene, path, SceneError)
    if got is not None:
        assert getattr(got[1], key) == float(value)


@given(data=mutated(PARAMS_YAML.read_bytes()))
@example(data=re.sub(rb"n_episodes: \d+", b"n_episodes: 3e4000", PARAMS_YAML.read_bytes()))
def test_mutated_params(tmp_path, data):
    path = tmp_path / "params.yaml"
    path.write_bytes(data)
    outcome(load_params, path, ConfigError)


@pytest.fixture(scope="module")
def model_text(model_file) -> bytes:
    return model_file.read_bytes()


@given(data=st.data())
def test_mutated_models(tmp_path, model_text, data):
    """A mutated model file is refused, or is a model set for the parameters' actions and
    feature layout; a truncated one is refused, or is the whole file."""
    params = committed_params()
    valid = load_models_bytes(tmp_path, model_text, params)
    text = data.draw(mutated(model_text))
    got = outcome(lambda p: load_models(p, params), write(tmp_path, "m.json", text), ModelError)
    if got is not None:
        assert got.names == list(params.actions.names)
        assert got.n_features == valid.n_features
        if model_text.startswith(text):
            assert same_models(got, valid)


@given(index=EXTREMES | st.text(max_size=5) | st.none())
@example(index=10**30)
@example(index=5.0)
def test_models_with_extreme_feature_indices(tmp_path, model_text, index):
    params = committed_params()
    document = json.loads(model_text)
    document["actions"][0]["feature_indices"] = [index]
    path = write(tmp_path, "m.json", json.dumps(document).encode())
    got = outcome(lambda p: load_models(p, params), path, ModelError)
    n = document["n_features"]
    assert (got is not None) == (
        isinstance(index, int) and not isinstance(index, bool) and 0 <= index < n
    )


def write(folder: Path, name: str, data: bytes) -> Path:
    path = folder / name
    path.write_bytes(data)
    return path


def load_models_bytes(folder: Path, text: bytes, params) -> ModelSet:
    return load_models(write(folder, "valid.json", text), params)


def same_models(a: ModelSet, b: ModelSet) -> bool:
    x = np.random.default_rng(0).random(a.n_features)
    return a.predict(x) == b.predict(x)


META = {
    "format_version": 1,
    "n_episodes": 12,
    "root_seed": 7,
    "fingerprint": "0123456789abcdef",
    "n_features": 975,
    "actions": ["forward", "left_20"],
    "headings_deg": [0.0, 20.0],
    "afforded_share": {"forward": 0.5, "left_20": 0.25},
}


@given(data=mutated(json.dumps(META, indent=2).encode()) | st.binary(max_size=100))
@example(data=b"[]")
@example(data=b'{"format_version": 1}')
def test_mutated_meta_json(tmp_path, data):
    path = write(tmp_path, "meta.json", data)
    outcome(_read_meta, path, DatasetError)


# -- point clouds and range images -------------------------------------------------------


@pytest.fixture(scope="module")
def clouds(tmp_path_factory) -> dict[str, bytes]:
    folder = tmp_path_factory.mktemp("clouds")
    out = {}
    for name, make in CLOUDS.items():
        make(folder / name)
        out[name] = (folder / name).read_bytes()
    return out


def read_cloud(path: Path):
    points = read_point_cloud(path)
    assert points.ndim == 2 and points.shape[1] == 3 and np.isfinite(points).all()
    return points


@pytest.mark.parametrize("name", list(CLOUDS))
@given(data=st.data())
def test_mutated_clouds(tmp_path, clouds, name, data):
    text = data.draw(mutated(clouds[name]))
    outcome(read_cloud, write(tmp_path, name, text), InputError)


@pytest.mark.parametrize("name", COUNTED)
@given(data=st.data())
def test_truncated_clouds_are_refused_or_whole(tmp_path, clouds, name, data):
    valid = clouds[name]
    cut = data.draw(st.integers(0, len(valid)))
    got = outcome(read_cloud, write(tmp_path, name, valid[:cut]), InputError)
    if got is not None:
        np.testing.assert_array_equal(got, read_cloud(write(tmp_path, "v" + name, valid)))


@given(cut=st.integers(0, 4000))
@example(cut=2507)  # inside the last number: "0.0744..." would read as "0.0"
def test_truncated_uos_scans_are_refused_or_whole_lines(tmp_path, clouds, cut):
    """A uos scan says nothing of its length: cut at a line end it is the lines before."""
    valid = clouds["scan.3d"]
    got = outcome(read_cloud, write(tmp_path, "scan.3d", valid[:cut]), InputError)
    if got is not None:
        whole = read_cloud(write(tmp_path, "valid.3d", valid))
        np.testing.assert_array_equal(got, whole[: len(got)])


@pytest.mark.parametrize("name", ["ascii.ply", "ascii.pcd", "scan.3d"])
def test_an_ascii_cloud_cut_inside_its_last_number_is_refused(tmp_path, clouds, name):
    """Found by the long profile: a PLY cut in its last number read as another number."""
    with pytest.raises(InputError, match="truncated: the last .* line has no line end"):
        read_cloud(write(tmp_path, name, clouds[name][:-3]))


@pytest.mark.parametrize("suffix", sorted({Path(n).suffix for n in CLOUDS}))
@given(data=st.binary(max_size=300))
def test_clouds_of_random_bytes(tmp_path, suffix, data):
    outcome(read_cloud, write(tmp_path, "random" + suffix, data), InputError)


HEADER_BOMBS = [
    (".npy", b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortran_order': False, 'shape': (10**12, 3), }"),
    (".ply", b"ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\nend_header\n"),
    (".pcd", b"FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nPOINTS 999999999999\nDATA binary\n"),
    (".3d", b"1 " * 5000),
]  # fmt: skip


def _npy(change) -> bytes:
    import io

    buffer = io.BytesIO()
    np.save(buffer, POINTS)
    return change(buffer.getvalue())


# Found by the long profile: header text numpy's tokenizer fails on, numbers too long to
# print, a huge echoed value.
HEADER_BOMBS += [
    (".npy", _npy(lambda b: b.replace(b"{'descr'", b" 'descr'"))),
    (".pcd", b"FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nWIDTH " + b"9" * 5000 + b"\nDATA ascii\n"),
    (".pcd", b"FIELDS x y z\nSIZE 8 8 8\nTYPE F F " + b"9" * 5000 + b"\nDATA ascii\n"),
    (".pcd", b"FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 " + b"3." * 5000 + b"\n"),
]  # fmt: skip


@pytest.mark.parametrize(("suffix", "data"), HEADER_BOMBS)
def test_headers_promising_more_than_the_file(tmp_path, suffix, data):
    with pytest.raises(InputError) as error:
        read_cloud(write(tmp_path, "bomb" + suffix, data))
    assert_one_line(error.value, tmp_path / ("bomb" + suffix))


@given(
    shape=st.lists(st.integers(0, 2**40), max_size=4).map(tuple),
    dtype=st.sampled_from(["<f8", "<f4", "<i8", "|u1", "|b1", "<U5", "|V0", "<c16"]),
    extra=st.integers(-8, 8),
)
@example(shape=(10**12, 3), dtype="<f8", extra=0)
@example(shape=(0, 144717, 1356281, 5873954), dtype="<f8", extra=0)
def test_npy_headers_against_the_data(tmp_path, shape, dtype, extra):
    """Whatever the header promises, the array is read only if the file holds it."""
    path = tmp_path / "a.npy"
    header = {"descr": dtype, "fortran_order": False, "shape": shape}
    need = int(np.prod(shape, dtype=object)) * np.dtype(dtype).itemsize
    written = max(min(need, 4096) + extra, 0)
    with open(path, "wb") as f:
        np.lib.format.write_array_header_1_0(f, header)
        f.write(b"\1" * written)
    got = outcome(load_npy_array, path, InputError)
    if written != need:
        assert got is None
    if got is not None:  # (numpy may still refuse a shape too big to index)
        assert got.shape == shape and got.dtype == np.dtype(dtype)


# -- the command line --------------------------------------------------------------------


def run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def assert_refused_or_answered(code, err, path) -> None:
    assert code in (0, 2), (code, err)
    if code == 2:
        (line,) = err.strip().splitlines()
        assert line.startswith("traversa: error: ") and str(path) in line, line


@pytest.mark.parametrize("name", list(CLOUDS))
@given(data=st.data())
def test_predict_on_mutated_clouds(tmp_path, capsys, clouds, model_file, name, data):
    path = write(tmp_path, name, data.draw(mutated(clouds[name])))
    code, _, err = run(capsys, "predict", path, "--models", model_file, "--json")
    assert_refused_or_answered(code, err, path)


@given(data=st.data())
def test_predict_on_truncated_clouds(tmp_path, capsys, clouds, model_file, data):
    name = data.draw(st.sampled_from(COUNTED))
    valid = write(tmp_path, "valid" + name, clouds[name])
    _, answer, _ = run(capsys, "predict", valid, "--models", model_file, "--json")
    cut = data.draw(st.integers(0, len(clouds[name])))
    path = write(tmp_path, name, clouds[name][:cut])
    code, out, err = run(capsys, "predict", path, "--models", model_file, "--json")
    assert_refused_or_answered(code, err, path)
    if code == 0:
        assert out == answer


@given(data=st.data())
def test_predict_with_mutated_models(tmp_path, capsys, model_text, data):
    image = tmp_path / "far.npy"
    np.save(image, np.full((360, 360), 4.0, dtype=np.float32))
    path = write(tmp_path, "models.json", data.draw(mutated(model_text)))
    code, _, err = run(capsys, "predict", image, "--models", path, "--json")
    assert_refused_or_answered(code, err, path)


@given(data=mutated(PARAMS_YAML.read_bytes()))
def test_commands_with_mutated_params(tmp_path, capsys, data):
    """The params file is read first: a bad one is refused naming it, a good one reaches the
    (bad) scene, which is refused naming it; no simulation runs."""
    params = write(tmp_path, "params.yaml", data)
    scene = write(tmp_path, "scene.json", b'{"objects": [{"shape": "cube"}]}')
    code, out, err = run(capsys, "scene", "run", scene, "--params", params)
    assert code == 2 and out == ""
    (line,) = err.strip().splitlines()
    assert line.startswith(f"traversa: error: {params}") or line.startswith(
        f"traversa: error: {scene}"
    ), line
