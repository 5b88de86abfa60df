"""The perception study's names for what it varies, shared by its tables and README's."""

from __future__ import annotations


def noise_label(noise_std_m: float) -> str:
    """A training noise level as the study's tables name it: "5 mm"."""
    return f"{noise_std_m * 1000:g} mm"
