"""params.yaml is the one source of parameters: it loads whatever values it holds, every key
is required, bad values are errors that name the field, and overlays merge over it."""

import dataclasses
import pickle

import pytest
import yaml

from tests.conftest import PARAMS_YAML, TINY_OVERLAY
from traversa import cli
from traversa.config import ConfigError, load_params, merge, read_yaml


def write(tmp_path, text):
    path = tmp_path / "overlay.yaml"
    path.write_text(text)
    return path


def as_yaml(value):
    """A loaded value as YAML spells it (tuples are lists)."""
    return [as_yaml(v) for v in value] if isinstance(value, tuple) else value


def test_the_loaded_params_are_the_files_values(params):
    data = read_yaml(PARAMS_YAML)
    assert [f.name for f in dataclasses.fields(params)] == list(data)
    for section, values in data.items():
        loaded = getattr(params, section)
        assert [f.name for f in dataclasses.fields(loaded)] == list(values), section
        for key, value in values.items():
            got = getattr(loaded, key)
            assert as_yaml(got) == value, f"{section}.{key}"
            if isinstance(value, list):
                assert isinstance(got, tuple), f"{section}.{key}"


def test_values_keep_their_types(params):
    assert isinstance(params.world.settle_steps, int)
    assert all(isinstance(h, float) for h in params.actions.headings_deg)  # 0, 20 in YAML
    assert isinstance(params.wandering.variants_run, bool)
    one = load_params(PARAMS_YAML, overlay={"scanner": {"max_range_m": 4}})
    assert one.scanner.max_range_m == 4.0 and isinstance(one.scanner.max_range_m, float)


def test_every_key_is_required(tmp_path):
    data = read_yaml(PARAMS_YAML)
    for section, values in data.items():
        for key in values:
            cut = {**data, section: {k: v for k, v in values.items() if k != key}}
            path = write(tmp_path, yaml.safe_dump(cut))
            with pytest.raises(ConfigError, match=f": {section}.{key}: missing key$"):
                load_params(path)
    cut = {k: v for k, v in data.items() if k != "robot"}
    with pytest.raises(ConfigError, match=": robot: missing section$"):
        load_params(write(tmp_path, yaml.safe_dump(cut)))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("scaner:\n  rows: 360\n", "scaner: unknown section (did you mean 'scanner'?)"),
        (
            "scanner:\n  max_rang_m: 3\n",
            "scanner.max_rang_m: unknown key (did you mean 'max_range_m'?)",
        ),
        ("scanner:\n  rows: 36.5\n", "scanner.rows: expected an integer, got 36.5"),
        ("scanner:\n  rows: '360'\n", "scanner.rows: expected an integer, got '360'"),
        ("scanner:\n  rows: true\n", "scanner.rows: expected an integer, got True"),
        ("scanner:\n  max_range_m: -1\n", "scanner.max_range_m: must be > 0"),
        ("scanner:\n  max_range_m: .inf\n", "scanner.max_range_m: expected a finite number"),
        ("scanner:\n  max_range_m: far\n", "scanner.max_range_m: expected a number, got 'far'"),
        ("scenes:\n  size_min_m: -0.2\n", "scenes.size_min_m: must be > 0"),
        ("scenes:\n  shapes: [box, cube]\n", "scenes.shapes: unknown shape 'cube'"),
        ("scenes:\n  shapes: box\n", "scenes.shapes: expected a list, got 'box'"),
        ("episodes:\n  n_episodes: many\n", "episodes.n_episodes: expected an integer"),
        ("episodes:\n  out_dir: ''\n", "episodes.out_dir: must not be empty"),
        ("world: [1, 2]\n", "world: expected a mapping"),
        ("features:\n  normals: pca\n", "features.normals: must be 'plane' or 'central'"),
        ("learning:\n  curve_sizes: [4, x]\n", "learning.curve_sizes[1]: expected an integer"),
        ("wandering:\n  variants_run: 1\n", "wandering.variants_run: expected true/false"),
        ("robot:\n  body_height_m: 100\n", "robot.body_height_m: chassis must be lower"),
        ("scanner: {rows: 360\n", "not valid YAML"),
    ],
)
def test_bad_params_name_the_problem(tmp_path, text, message):
    with pytest.raises(ConfigError) as info:
        load_params(PARAMS_YAML, overlay=write(tmp_path, text))
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_checks_across_sections_name_the_field(params):
    s = params.scanner
    bad = next(g for g in range(5, 40) if s.rows % g or s.cols % g)
    with pytest.raises(ConfigError, match=f"features.grid_px: {bad} does not divide the"):
        load_params(PARAMS_YAML, overlay={"features": {"grid_px": bad}})
    n = len(params.actions.headings_deg)
    with pytest.raises(ConfigError, match=f"actions.names: has 2 names for {n} headings"):
        load_params(PARAMS_YAML, overlay={"actions": {"names": ["a", "b"]}})
    g = params.features.grid_px
    plane = {"normals": "plane", "normal_max_px": g - 1}
    with pytest.raises(ConfigError, match=f"features.normal_max_px: {g - 1}: a grid's plane"):
        load_params(PARAMS_YAML, overlay={"features": plane})
    central = load_params(PARAMS_YAML, overlay={"features": {**plane, "normals": "central"}})
    assert central.features.normal_max_px == g - 1


def test_an_overlay_changes_only_its_keys(params, tiny_params):
    overlay = read_yaml(TINY_OVERLAY)
    assert tiny_params.scanner.rows == overlay["scanner"]["rows"]
    assert tiny_params.scanner.fan_deg == params.scanner.fan_deg  # not in the overlay
    assert tiny_params.world == params.world
    assert merge({"a": {"b": 1, "c": 2}, "d": 3}, {"a": {"b": 4}}) == {
        "a": {"b": 4, "c": 2},
        "d": 3,
    }


def test_replace_validates_and_params_pickle(params):
    fewer = dataclasses.replace(params.learning, n_test=params.learning.n_test + 1)
    assert fewer.n_test == params.learning.n_test + 1
    with pytest.raises(ValueError, match="must be >= 1"):
        dataclasses.replace(params.learning, n_test=0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.learning.n_test = 1
    again = pickle.loads(pickle.dumps(params))
    assert again == params and hash(again) == hash(params)


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="nope.yaml: cannot read"):
        load_params(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="expected a mapping of sections"):
        load_params(write(tmp_path, "- 1\n"))


def test_the_command_line_needs_a_params_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["learn"]) == cli.EXIT_USAGE
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "no params.yaml in" in lines[0]
