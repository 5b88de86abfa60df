"""Checks' views of the features beyond what the package computes: every feature's name,
and the per-pixel normals the histograms bin."""

from __future__ import annotations

import numpy as np

from traversa.config import FeatureParams, ScannerParams
from traversa.perception.features import (
    _central_normals,
    _padded_directions,
    _plane_image,
    feature_index_table,
    normal_halo_px,
)
from traversa.perception.scanner import check_range_image


def feature_names(scanner_params: ScannerParams, feature_params: FeatureParams) -> list[str]:
    """Names like ``r03c17_min`` and ``r03c17_phi08``: grid row, column, kind and bin."""
    return feature_index_table(scanner_params, feature_params)["name"].tolist()


def normal_vectors(range_image, scanner_params: ScannerParams, feature_params: FeatureParams):
    """(rows, cols, 3) unit normals in the scanner frame, turned toward the scanner, from
    the estimator of ``feature_params``; NaN where a pixel has none."""
    image = check_range_image(range_image, scanner_params)
    if feature_params.normals == "plane":
        return _plane_image(image, scanner_params, feature_params)[2]
    halo = normal_halo_px(feature_params)
    padded = np.pad(image, halo, constant_values=scanner_params.max_range_m)
    normals, valid = _central_normals(
        padded, _padded_directions(scanner_params, halo), scanner_params
    )
    out = np.full((*valid.shape, 3), np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        out[valid] = (normals / np.sqrt((normals * normals).sum(axis=0))).T
    return out
