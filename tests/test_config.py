"""Bad parameters are errors that name the field; good ones load."""

import pytest

from traversa.config import ConfigError, Params, load_params


def write(tmp_path, text):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    return path


def test_committed_params_load_and_match_the_paper():
    params = load_params("params.yaml")
    assert params.scanner.rows == params.scanner.cols == 360
    assert len(params.actions.headings_deg) == 7
    assert params.episodes.n_episodes == 3000


def test_missing_keys_take_defaults(tmp_path):
    assert load_params(write(tmp_path, "scanner:\n  rows: 360\n")) == Params()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("scaner:\n  rows: 360\n", "scaner: unknown section (did you mean 'scanner'?)"),
        (
            "scanner:\n  max_rang_m: 3\n",
            "scanner.max_rang_m: unknown key (did you mean 'max_range_m'?)",
        ),
        ("scanner:\n  rows: 36.5\n", "scanner.rows: expected an integer, got 36.5"),
        ("scanner:\n  max_range_m: -1\n", "scanner.max_range_m: must be > 0"),
        ("scenes:\n  size_min_m: -0.2\n", "scenes.size_min_m: must be > 0"),
        (
            "features:\n  grid_px: 7\n",
            "features.grid_px: 7 does not divide the 360 x 360 range image",
        ),
        ("actions:\n  names: [a, b]\n", "actions.names: has 2 names for 7 headings"),
        ("scenes:\n  shapes: [box, cube]\n", "scenes.shapes: unknown shape 'cube'"),
        ("episodes:\n  n_episodes: many\n", "episodes.n_episodes: expected an integer"),
        ("world: [1, 2]\n", "world: expected a mapping"),
        ("features:\n  normals: pca\n", "features.normals: must be 'plane' or 'central'"),
        (
            "features:\n  normal_max_px: 11\n",
            "features.normal_max_px: 11: a grid's plane windows must reach less than a grid",
        ),
        ("scanner: {rows: 360\n", "not valid YAML"),
    ],
)
def test_bad_params_name_the_problem(tmp_path, text, message):
    with pytest.raises(ConfigError) as info:
        load_params(write(tmp_path, text))
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_params(tmp_path / "nope.yaml")


def test_committed_params_are_the_documented_defaults():
    """params.yaml spells out every default, so reading either tells the same story."""
    assert load_params("params.yaml") == Params()
