"""README's result tables are the committed metrics' (``python -m traversa.reporting.readme``)."""

from pathlib import Path

import pytest

from traversa.reporting import readme

ROOT = Path(__file__).parents[2]


def test_readme_tables_are_written_from_the_metrics():
    metrics = readme.load_metrics(ROOT / "reports")
    expected = readme.blocks(metrics)
    found = readme.current_blocks((ROOT / "README.md").read_text(), expected)
    for name, block in expected.items():
        assert found[name] is not None, f"README.md has no <!-- {name}:begin --> markers"
        assert found[name] == block, (
            f"README's {name} table is stale: python -m traversa.reporting.readme"
        )


def test_a_stale_table_is_rewritten(tmp_path):
    metrics = readme.load_metrics(ROOT / "reports")
    (tmp_path / "metrics").mkdir()
    for name in metrics:
        (tmp_path / "metrics" / f"{name}.json").write_text(
            (ROOT / "reports" / "metrics" / f"{name}.json").read_text()
        )
    stale = tmp_path / "README.md"
    stale.write_text(
        "# x\n<!-- results:begin -->\nold\n<!-- results:end -->\n"
        "<!-- perception-study:begin -->\n<!-- perception-study:end -->\n"
        "<!-- missing-data-verdicts:begin -->\n<!-- missing-data-verdicts:end -->\n"
    )
    assert readme.rewrite(stale, tmp_path)
    assert readme.current_blocks(stale.read_text(), ["results"])["results"] == (
        readme.results_table(metrics)
    )
    assert not readme.rewrite(stale, tmp_path)
    with pytest.raises(SystemExit):
        (tmp_path / "README.md").write_text("no markers\n")
        readme.rewrite(tmp_path / "README.md", tmp_path)


def test_the_readme_stays_one_screen_or_two():
    """Details belong in docs/: the README is what it is, the commands, the results and a
    map, under 12 KB."""
    assert len((ROOT / "README.md").read_bytes()) < 12 * 1024
