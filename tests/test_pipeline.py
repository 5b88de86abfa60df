"""The DVC pipeline and params.yaml agree: every parameter a stage depends on exists, and
every section of params.yaml is read by some stage (else `dvc repro` fails late, or a
changed value reruns nothing)."""

from pathlib import Path

import pytest
import yaml

from traversa.config import load_params

ROOT = Path(__file__).parent.parent
STAGES = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())


def stage_params(stage: dict) -> list[str]:
    names = []
    for entry in stage.get("params", []):
        names += list(entry) if isinstance(entry, dict) else [entry]
    return names


@pytest.mark.parametrize("name", sorted(STAGES))
def test_every_stage_parameter_is_in_params_yaml(name):
    for key in stage_params(STAGES[name]):
        node = PARAMS
        for part in key.split("."):
            assert isinstance(node, dict) and part in node, f"{name}: {key} not in params.yaml"
            node = node[part]


#: Sections that say where the work runs, never what it computes: no stage reruns for them.
RUN_ONLY = {"engine"}


def test_every_params_section_is_read_by_a_stage():
    read = {key.split(".")[0] for stage in STAGES.values() for key in stage_params(stage)}
    assert set(PARAMS) - RUN_ONLY <= read, sorted(set(PARAMS) - RUN_ONLY - read)
    assert not RUN_ONLY & read, "a run-only section changes no result; no stage lists it"


def test_params_yaml_is_valid_and_complete():
    """Each section of the configuration is written out: the committed file, not the
    defaults in config.py, is what the pipeline ran with."""
    params = load_params(ROOT / "params.yaml")
    assert set(PARAMS) == {f for f in params.__dataclass_fields__}
