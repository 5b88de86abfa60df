"""The order in which the robot asks its actions (Sec. V-B's motivation module).

Apart from the controller so that what only needs the order (the walks that label the
robot's own experience) does not depend on how the controller perceives and decides.
"""

from __future__ import annotations

from collections.abc import Sequence

from traversa.world.robot import Action


def default_priorities(actions: Sequence[Action]) -> list[str]:
    """Forward first, then ever sharper turns, left before right at each sharpness
    (forward, left_20, right_20, left_40, right_40, left_60, right_60): the motivation
    module of Sec. V-B wants to go forward as much as possible."""
    order = sorted(actions, key=lambda a: (abs(a.heading_deg), a.heading_deg < 0))
    return [a.name for a in order]
