"""Perception (Sec. III-A, Fig. 2): the 3D range scanner, and the features of a range image
(distances and surface normals over a grid); ``perception.clouds`` makes range images of
real scanners' point clouds.

The names a user imports: :func:`scan` (a range image of a world) and
:func:`compute_features` (its feature vector, what the models decide on).
"""

from traversa.perception.features import compute_features
from traversa.perception.scanner import scan

__all__ = ["compute_features", "scan"]
