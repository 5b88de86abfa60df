"""Perception (Sec. III-A, Fig. 2): the 3D range scanner, and the features of a range image
(distances and surface normals over a grid)."""
