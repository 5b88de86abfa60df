"""The perception study as README's markdown table (notebook 06 shows it too; a test
keeps README's equal to the metrics)."""

from __future__ import annotations

from traversa.experiments.study_labels import noise_label


def markdown_table(
    study_metrics: dict, times: dict | None = None, train_noise_m: float | None = None
) -> str:
    """The study as a markdown table (README's, kept equal to the metrics by a test):
    one row per variant and training noise (only ``train_noise_m``'s, if given), the
    pipeline's own in bold; with ``times`` (``feature_times``) a column of milliseconds
    per image."""
    header = (
        "| normals | training noise | test accuracy (worst action) | Fig. 6 / office, reality"
        " | Fig. 6 / office, harsh | floor bin at 1 cm |"
    )
    lines = [header + (" ms per image |" if times else ""), "|---" * (7 if times else 6) + "|"]
    for r in study_metrics["variants"]:
        if train_noise_m is not None and r["train_noise_m"] != train_noise_m:
            continue
        mark = "**" if r == study_metrics["default"] else ""
        noise = noise_label(r["train_noise_m"])
        cells = [
            r["variant"],
            noise,
            f"{r['test_accuracy']:.1%} ({r['worst_test_accuracy']:.1%})",
            f"{r['fig6_reality_accuracy']:.1%} / {r['office_reality_accuracy']:.1%}",
            f"{r['fig6_harsh_accuracy']:.1%} / {r['office_harsh_accuracy']:.1%}",
            f"{r['floor_bin_share_1cm']:.1%}",
        ]
        if times:
            cells.append(f"{times['ms_per_image'][r['variant']][noise]:.1f}")
        lines.append("| " + " | ".join(f"{mark}{c}{mark}" for c in cells) + " |")
    return "\n".join(lines) + "\n"
