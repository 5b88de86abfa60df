"""Reading rerun recordings back, for the tests' checks of what was written (the package
only writes them): entity paths, rows and columns of a component, the blueprint."""

from __future__ import annotations

from pathlib import Path

from rerun.chunk import RrdReader


def _chunks(path: str | Path):
    return RrdReader(path).stream()


def read_entity_paths(path: str | Path) -> dict[str, int]:
    """Rows per entity path in a recording (reads every chunk, so it also checks the file)."""
    rows: dict[str, int] = {}
    for chunk in _chunks(path):
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


def read_rows(path: str | Path, entity: str, component: str, timeline: str | None = None) -> list:
    """One component's rows on one entity, in the order they were logged (row ids), as
    (time on ``timeline``, value) pairs, the time None for a static row or one not on
    that timeline; or the values alone if ``timeline`` is None.

    ``component`` is the column name rerun stores, e.g. "Transform3D:translation". Each
    row's value is the list of that row's instances.
    """
    rows = []
    for chunk in _chunks(path):
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        values = batch.column(component).to_pylist()
        ids = batch.column("rerun.controls.RowId").to_pylist()
        if timeline is not None and timeline in batch.schema.names:
            times = batch.column(timeline).to_pylist()
        else:
            times = [None] * len(values)
        rows.extend(zip(ids, times, values, strict=True))
    rows.sort(key=lambda r: r[0])  # row ids grow in logging order
    if timeline is None:
        return [value for _, _, value in rows]
    return [(time, value) for _, time, value in rows]


def read_column(path: str | Path, entity: str, component: str) -> list:
    """One component's values on one entity, in logging order (static rows first)."""
    return read_rows(path, entity, component)


def read_blueprint(path: str | Path) -> dict:
    """The recording's blueprint: its views (``class``: "3D", "2D", "TimeSeries",
    "TextLog", ...; ``name``; ``origin``), the time panel's timeline, and the viewport's
    auto_layout / auto_views flags. Empty if the file holds no blueprint."""
    reader = RrdReader(path)
    stores = reader.blueprints()
    if not stores:
        return {}
    out: dict = {"views": []}
    fields = {
        "ViewBlueprint:class_identifier": "class",
        "ViewBlueprint:display_name": "name",
        "ViewBlueprint:space_origin": "origin",
    }
    for chunk in reader.stream(store=stores[0]):
        row = {k: v[-1] for k, v in chunk.to_record_batch().to_pydict().items() if v}
        if "ViewBlueprint:class_identifier" in row:
            out["views"].append({fields[k]: row[k][0] for k in fields if row.get(k)})
        if row.get("TimePanelBlueprint:timeline"):
            out["timeline"] = row["TimePanelBlueprint:timeline"][0]
        for flag in ("auto_layout", "auto_views"):
            if row.get(f"ViewportBlueprint:{flag}"):
                out[flag] = row[f"ViewportBlueprint:{flag}"][0]
    out["views"].sort(key=lambda v: (v.get("class", ""), v.get("origin", "")))
    return out
