"""Notebook 04's small tables and sentences (Sec. V-B, wandering): its parameters, the
threshold search's plateau in words, and the decisions by how many actions they asked."""

from __future__ import annotations

import pandas as pd

from traversa.config import Params
from traversa.experiments import deviations
from traversa.experiments.wandering import METRICS


def parameters_table(params: Params) -> pd.DataFrame:
    """The room, wandering and experience parameters the notebook runs with."""
    rows = [
        ("room", "side (m)", params.room.size_m),
        ("room", "objects", params.room.n_objects),
        ("wandering", "rooms", params.wandering.n_rooms),
        ("wandering", "actions per run", params.wandering.n_actions),
        ("wandering", "economy repeats", params.wandering.economy_repeats),
        ("experience", "training rooms (walks)", params.experience.n_rooms),
        ("experience", "states per walk", params.experience.steps_per_room),
        ("experience", "walk policy", params.experience.policy),
        ("experience", "features kept at most", params.experience.max_features),
    ]
    return pd.DataFrame(rows, columns=["section", "parameter", "value"])


def plateau_sentence(plateau: pd.DataFrame) -> str:
    """Whether the threshold search flattens before the cap (``experience.search_plateau``),
    in one sentence written from the table, so the claim follows the numbers."""
    flat = int(plateau["flat_before_half_the_cap"].sum())
    ending = (
        "; the others still gain towards the cap."
        if flat < len(plateau)
        else ": the search flattens well before the cap."
    )
    return (
        f"{flat} of {len(plateau)} actions come within half a point of their best selection"
        " accuracy at half the cap or fewer features" + ending
    )


def decisions_by_requests(decisions: pd.DataFrame) -> pd.DataFrame:
    """Per number of actions a decision asked for: how many decisions, their median rays,
    grids and full-scan costs, and the median and slowest decision time (ms)."""
    by_requests = decisions.groupby("requests")
    return pd.concat(
        [
            by_requests.size().rename("decisions"),
            by_requests[["rays", "grids", "full_scan_ms", "full_features_ms"]].median(),
            by_requests["decision_ms"].agg(["median", "max"]).add_prefix("decision_ms_"),
        ],
        axis=1,
    ).round(2)


def _pct(x):
    return None if x is None else round(100 * float(x), 1)


def economy_view(summary: dict) -> pd.DataFrame:
    """Notebook 04's table of the perceptual economy: the paper's savings beside ours, per
    request and per decision, for the robot as deployed and as in the paper (%): the timed
    shares, then the counted ones (``deterministic``), which carry the claim."""
    rows = []
    for key, label in (("scan_time_saving", "scan time"), ("feature_time_saving", "feature time")):
        rows.append(
            {
                "saving": label,
                "paper_%": _pct(summary["paper"][key]),
                "per_request_%": _pct(summary[key]),
                "per_decision_%": _pct(summary["per_decision"][key]),
                "as_paper_per_request_%": _pct(summary["as_paper"][key]),
                "as_paper_per_decision_%": _pct(summary["as_paper"]["per_decision"][key]),
            }
        )
    counted = (
        ("ray_saving", "rays cast"),
        ("pixel_saving", "pixels cast"),
        ("grid_saving", "grids computed"),
    )
    for key, label in counted:
        mine, paper = summary["deterministic"], summary["as_paper"]["deterministic"]
        rows.append(
            {
                "saving": label,
                "paper_%": None,
                "per_request_%": _pct(mine["per_request"][key]),
                "per_decision_%": _pct(mine["per_decision"][key]),
                "as_paper_per_request_%": _pct(paper["per_request"][key]),
                "as_paper_per_decision_%": _pct(paper["per_decision"][key]),
            }
        )
    rows.append(
        {
            "saving": "scan rows (pitching scanner)",
            "paper_%": None,
            **{
                f"{prefix}per_{kind}_%": _pct(s["deterministic"]["scan_rows"][f"per_{kind}_saving"])
                for prefix, s in (("", summary), ("as_paper_", summary["as_paper"]))
                for kind in ("request", "decision")
            },
        }
    )
    return pd.DataFrame(rows)


def decision_time_view(summary: dict) -> pd.DataFrame:
    """Per controller (as deployed, as in the paper; a column each), the wall times of its
    decisions in the room runs (ms), and the full perception's in the replay's states."""
    rows = []
    for name, s in (("affordance", summary), ("affordance_as_paper", summary["as_paper"])):
        d = s["decision_time"]
        rows.append(
            {
                "controller": name,
                "decisions": d["decisions"],
                "requests_per_decision": round(d["mean_requests"], 2),
                **{
                    f"decision_{k}": round(d[k], 2)
                    for k in ("median_ms", "mean_ms", "p95_ms", "p99_ms", "max_ms")
                },
                "share_over_30_ms_%": _pct(d["share_over_30"]),
                "full_perception_median_ms": round(
                    s["per_decision"]["full_perception_ms"]["median"], 2
                ),
            }
        )
    return pd.DataFrame(rows).set_index("controller").T.rename_axis("decision time")


def deviations_view(metrics: dict) -> pd.DataFrame:
    """Per deviation (``wandering.json``'s ``deviations``): the mean stops and distance of
    the paper's robot with it alone and of the deployed robot without it, with the change
    each makes to the robot it modifies (Δ)."""
    d = metrics["deviations"]
    sides = (
        ("added_to_paper", "added to the paper's robot"),
        ("removed_from_deployed", "removed from the deployed robot"),
    )
    columns = (
        ("stops", "stops"),
        ("stops_delta", "Δ stops"),
        ("distance_m", "distance_m"),
        ("distance_delta_m", "Δ distance_m"),
    )
    table = pd.DataFrame(
        {
            (label, shown): [d[n][side][key] for n in deviations.NAMES]
            for side, label in sides
            for key, shown in columns
        },
        index=pd.Index(deviations.NAMES, name="deviation"),
    )
    return table.round(2)


def deviations_sentence(metrics: dict) -> str:
    """Which deviation moves the stops most each way, in words written from
    ``deviations``."""
    d = metrics["deviations"]
    paper, deployed = d["paper"], d["deployed"]
    add = min(deviations.NAMES, key=lambda n: d[n]["added_to_paper"]["stops_delta"])
    drop = max(deviations.NAMES, key=lambda n: d[n]["removed_from_deployed"]["stops_delta"])
    a, r = d[add]["added_to_paper"], d[drop]["removed_from_deployed"]
    return (
        f"The paper's robot stops {paper['stops']:.1f} times in {paper['distance_m']:.1f} m,"
        f" the deployed one {deployed['stops']:.1f} times in {deployed['distance_m']:.1f} m"
        f" (means over rooms). Added alone to the paper's robot, `{add}` "
        + ("lowers the stops most" if a["stops_delta"] < 0 else "raises the stops least")
        + f": {a['stops']:.1f} stops ({a['stops_delta']:+.1f}), {a['distance_m']:.1f} m"
        f" ({a['distance_delta_m']:+.1f}). Removed alone from the deployed robot, `{drop}` "
        + ("raises the stops most" if r["stops_delta"] > 0 else "lowers the stops least")
        + f": {r['stops']:.1f} stops ({r['stops_delta']:+.1f}), {r['distance_m']:.1f} m"
        f" ({r['distance_delta_m']:+.1f})."
    )


def controller_view(metrics: dict, quantities=METRICS) -> pd.DataFrame:
    """One row per controller (``wandering_metrics``' controllers and variants), the mean
    over rooms of each quantity; its std in the ``_std`` columns when asked."""
    merged = {**metrics["controllers"], **metrics["variants"]}
    return pd.DataFrame(
        [{"controller": n, **{q: m[q]["mean"] for q in quantities}} for n, m in merged.items()]
    ).round(2)


def stuck_view(metrics: dict) -> pd.DataFrame:
    """Per learned controller, its stuck episodes (two or more stops in a row) and the
    shapes of the objects touched in them."""
    rows = []
    for name, s in metrics["stuck"].items():
        rows.append(
            {
                "controller": name,
                "stuck_episodes": s["episodes"],
                "stuck_actions": s["stuck_steps"],
                "share_of_actions_%": round(100 * s["share_of_actions"], 1),
                "longest": s["longest"],
                "runs_with_one": s["runs_with_an_episode"],
                **{
                    f"touched {SHORT_SHAPES.get(k, k)}": v
                    for k, v in s["objects_touched_by_shape"].items()
                },
            }
        )
    return pd.DataFrame(rows).fillna(0).convert_dtypes()


#: Shape names short enough for a table's column.
SHORT_SHAPES = {"cylinder_upright": "upright cyl.", "cylinder_lying": "lying cyl."}


def stuck_shapes_sentence(metrics: dict, controller: str = "affordance_as_paper") -> str:
    """Which shapes a controller's stuck episodes touched, most first, in a sentence."""
    s = metrics["stuck"].get(controller)
    if not s or not s["episodes"]:
        return f"`{controller}` got stuck in no run."
    touched = sorted(s["objects_touched_by_shape"].items(), key=lambda kv: -kv[1])
    parts = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in touched)
    most = [k.replace("_", " ") for k, v in touched if v == touched[0][1]] if touched else []
    top = " and ".join(most) if most else "none"
    return (
        f"`{controller}` got stuck {s['episodes']} times ({s['stuck_steps']} actions); the"
        f" objects touched while stuck, by shape: {parts}. Most often: {top}"
        + (" (tied)." if len(most) > 1 else ".")
    )
