"""The learned controllers as sets of deviations from the paper: which of the four changes
the deployed robot makes (docs/deviations.md) a controller keeps, and what each one is
worth when added alone to the paper's robot or removed alone from the deployed one.

A ``Deviations`` names its controller (``name``), so the wandering runs, their metrics and
notebook 04's table all read one definition, and any of the 16 combinations can be run.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

#: The four deviations, in the order tables list them.
NAMES = ("experience", "margin", "veto", "turns")
#: The name a controller takes when only this deviation is removed from the deployed one.
REMOVED = {
    "experience": "scenes_only",
    "margin": "sign",
    "veto": "memoryless",
    "turns": "action_turns",
}
DEPLOYED_NAME = "affordance"
PAPER_NAME = "affordance_as_paper"


@dataclass(frozen=True)
class Deviations:
    """Which deviations a learned controller makes; all off is the paper's robot."""

    experience: bool = False
    """Models learned from the episodes and the robot's walks (else the episodes alone)."""
    margin: bool = False
    """Act above ``wandering.decision_margin`` (else on the decision value's sign)."""
    veto: bool = False
    """No action stopped since the last success is asked again (else memoryless)."""
    turns: bool = False
    """A random turn is a turn on the spot (else a turning action of the seven)."""

    @property
    def model_set(self) -> str:
        """The model set's key in the mapping the controllers are given."""
        return "experienced" if self.experience else "scenes_only"

    @property
    def on(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self) if getattr(self, f.name))

    @property
    def name(self) -> str:
        """``affordance`` (all four), ``affordance_as_paper`` (none), ``affordance_<what
        is gone>`` (all but one), else ``affordance_as_paper_plus_<each kept>``."""
        on = self.on
        if len(on) == len(NAMES):
            return DEPLOYED_NAME
        if len(on) == len(NAMES) - 1:
            (off,) = set(NAMES) - set(on)
            return f"{DEPLOYED_NAME}_{REMOVED[off]}"
        return "_plus_".join([PAPER_NAME, *on])


DEPLOYED = Deviations(True, True, True, True)
PAPER = Deviations()


def removed(name: str) -> Deviations:
    """The deployed robot without deviation ``name``."""
    return Deviations(**{n: n != name for n in NAMES})


def added(name: str) -> Deviations:
    """The paper's robot with deviation ``name`` alone."""
    return Deviations(**{n: n == name for n in NAMES})


#: The learned controllers run, by name: the deployed robot, each deviation removed alone
#: (``affordance_sign`` ...), none (the paper's robot), each added alone.
RUN = (
    DEPLOYED,
    removed("margin"),
    removed("veto"),
    removed("experience"),
    removed("turns"),
    PAPER,
    *(added(n) for n in NAMES),
)
LEARNED = {d.name: d for d in RUN}


def _stops_distance(metrics: dict, name: str) -> dict:
    m = metrics[name]
    return {"stops": m["stops"]["mean"], "distance_m": m["distance_m"]["mean"]}


def _against(metrics: dict, name: str, reference: dict) -> dict:
    own = _stops_distance(metrics, name)
    return {
        **own,
        "stops_delta": round(own["stops"] - reference["stops"], 4),
        "distance_delta_m": round(own["distance_m"] - reference["distance_m"], 4),
    }


def deviations_summary(metrics: dict) -> dict | None:
    """Per deviation, the mean stops and distance of the paper's robot with it alone and
    of the deployed robot without it, each with its difference to the robot it changes
    (``*_delta``: the variant minus the paper's robot, or minus the deployed one). ``metrics``:
    per controller name, ``{"stops": {"mean"}, "distance_m": {"mean"}, ...}``; None when a
    controller needed is missing."""
    needed = [DEPLOYED.name, PAPER.name, *(d(n).name for n in NAMES for d in (added, removed))]
    if any(name not in metrics for name in needed):
        return None
    paper = _stops_distance(metrics, PAPER.name)
    deployed = _stops_distance(metrics, DEPLOYED.name)
    return {
        "paper": paper,
        "deployed": deployed,
        **{
            n: {
                "added_to_paper": _against(metrics, added(n).name, paper),
                "removed_from_deployed": _against(metrics, removed(n).name, deployed),
            }
            for n in NAMES
        },
    }
