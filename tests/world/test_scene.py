"""Scene files: the documented format parses, and malformed files name their problem."""

import json

import pytest

from traversa.world.scene import ObjectSpec, SceneError, load_scene, scene_from_dict, scene_to_dict


def test_round_trip(tmp_path):
    objects = [
        ObjectSpec("box", 0.3, 0.8, 0.0, 10.0),
        ObjectSpec("cylinder_lying", 0.25, 1.0, -0.4, 90.0, length=0.5),
    ]
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene_to_dict(objects)))
    assert load_scene(path) == objects


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"objects": [{"shape": "cube", "size": 0.3, "x": 1, "y": 0}]}, "objects[0].shape: 'cube'"),
        (
            {"objects": [{"shape": "box", "size": -0.3, "x": 1, "y": 0}]},
            "objects[0].size: must be > 0",
        ),
        ({"objects": [{"shape": "box", "x": 1, "y": 0}]}, "objects[0]: missing key 'size'"),
        ({"objects": [{"shape": "box", "size": 0.3, "x": "1", "y": 0}]}, "objects[0].x: expected"),
        (
            {"objects": [{"shape": "box", "size": 0.3, "x": 1, "y": 0, "colour": 1}]},
            "unknown key 'colour'",
        ),
        (
            {"objects": [{"shape": "box", "size": 0.3, "x": 1, "y": 0, "length": 1}]},
            "only cylinders",
        ),
        ({"objects": {}}, "objects: expected a list"),
        ({"things": []}, "unknown key 'things'"),
    ],
)
def test_malformed_scenes_name_the_problem(data, message):
    with pytest.raises(SceneError, match=message.replace("[", r"\[").replace("]", r"\]")):
        scene_from_dict(data)


def test_invalid_json_names_the_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"objects": [')
    with pytest.raises(SceneError, match="broken.json: not valid JSON"):
        load_scene(path)
