"""Okabe & Ito's colour-blind-safe palette, the one the figures and the recordings draw
their colours from (as hex for matplotlib, as 0-255 RGB for rerun)."""

from __future__ import annotations

#: Okabe-Ito: the colour-blind-safe palette every figure draws its colours from.
OKABE_ITO = {
    "orange": "#E69F00",
    "sky": "#56B4E9",
    "green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
    "grey": "#7f7f7f",
    "black": "#000000",
}


def rgb(hex_colour: str) -> tuple[int, int, int]:
    """A ``#RRGGBB`` colour as 0-255 integers."""
    value = hex_colour.lstrip("#")
    return (int(value[0:2], 16), int(value[2:4], 16), int(value[4:6], 16))
