"""Point clouds: projecting a scan's points gives the scan back, in memory and through
.ply, .pcd and .npy files; malformed files are one InputError line naming the file."""

import dataclasses
import json
import struct

import numpy as np
import pytest

from tests.conftest import committed_params
from tests.helpers_scans import range_image_of
from traversa.cli import main
from traversa.config import Params, ScannerParams
from traversa.experiments import episodes
from traversa.experiments.real_scans import RaisedTiltedScanner, RealScanner, true_pose
from traversa.perception import scanner
from traversa.perception.clouds import levelling, pointcloud
from traversa.perception.clouds.cloud_formats import read_point_cloud, write_pcd, write_ply
from traversa.perception.clouds.input_files import InputError
from traversa.perception.clouds.pointcloud import fill_gaps, project_points
from traversa.world.scene import ObjectSpec


def simulated_scan(world, params: Params, seed: int) -> np.ndarray:
    world.reset(episodes.sample_scene(np.random.default_rng(seed), params.scenes, params.robot))
    return scanner.scan(world, params.scanner)


def assert_same_image(got, expected, sp: ScannerParams):
    assert got.shape == expected.shape and got.dtype == np.float32
    np.testing.assert_array_equal(scanner.miss_mask(got, sp), scanner.miss_mask(expected, sp))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-5)


def beam(sp: ScannerParams, i: float, j: float, r: float) -> np.ndarray:
    """The point at range r along the beam through continuous pixel position (i, j)
    (i + 0.5, j + 0.5 is the centre of pixel (i, j))."""
    p = np.radians(sp.pitch_deg * (1 - 2 * i / sp.rows))
    a = np.radians(sp.fan_deg / 2 * (1 - 2 * j / sp.cols))
    return r * np.array([np.cos(a) * np.cos(p), np.sin(a), np.cos(a) * np.sin(p)])


# -- projection -----------------------------------------------------------------------


@pytest.mark.parametrize("which", ["params", "tiny_params"])
@pytest.mark.parametrize("seed", [0, 1])
def test_projecting_a_scans_points_gives_the_scan_back(world, request, which, seed):
    params = request.getfixturevalue(which)
    image = simulated_scan(world, params, seed)
    sp = params.scanner
    hits = ~scanner.miss_mask(image, sp)
    assert 0.1 < hits.mean() < 0.9  # floor and objects hit, the sky missed
    got = project_points(scanner.scan_points(image, sp), sp)
    assert_same_image(got, image, sp)


def test_the_nearest_point_in_a_pixel_wins():
    sp = dataclasses.replace(committed_params().scanner, rows=6, cols=8)
    points = [beam(sp, 2.5, 3.5, r) for r in (2.0, 0.7, 3.0)]
    points.append(beam(sp, 2.9, 3.1, 1.5))  # off-centre, still in pixel (2, 3)
    points.append(beam(sp, 4.5, 0.5, 1.25))
    image = project_points(np.array(points), sp)
    expected = np.full((6, 8), sp.max_range_m, dtype=np.float32)
    expected[2, 3], expected[4, 0] = 0.7, 1.25
    np.testing.assert_allclose(image, expected, atol=1e-6)


def test_points_go_to_the_pixel_whose_centre_angles_are_nearest():
    sp = dataclasses.replace(
        committed_params().scanner, rows=7, cols=9, fan_deg=150.0, pitch_deg=60.0, max_range_m=5.0
    )
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(400, 3))
    directions[:, 0] = np.abs(directions[:, 0])
    points = (
        directions
        / np.linalg.norm(directions, axis=1)[:, None]
        * rng.uniform(0.1, 4.9, 400)[:, None]
    )
    image = project_points(points, sp)
    pitch_c, fan_c = (np.radians(c) for c in scanner.pixel_angles_deg(sp))
    expected = np.full((7, 9), sp.max_range_m)
    for x, y, z in points:
        r, p, a = (
            np.sqrt(x * x + y * y + z * z),
            np.arctan2(z, x),
            np.arcsin(y / np.linalg.norm((x, y, z))),
        )
        half_row, half_col = (
            np.radians(sp.pitch_deg) / sp.rows,
            np.radians(sp.fan_deg / 2) / sp.cols,
        )
        if abs(p) > np.radians(sp.pitch_deg) or abs(a) > np.radians(sp.fan_deg / 2):
            continue
        i, j = np.argmin(np.abs(pitch_c - p)), np.argmin(np.abs(fan_c - a))
        assert abs(pitch_c[i] - p) <= half_row + 1e-12 and abs(fan_c[j] - a) <= half_col + 1e-12
        expected[i, j] = min(expected[i, j], r)
    assert (expected < sp.max_range_m).sum() > 50
    np.testing.assert_allclose(image, expected, atol=1e-6)


def test_points_outside_the_span_behind_or_beyond_range_are_dropped():
    sp = dataclasses.replace(committed_params().scanner, rows=10, cols=10, fan_deg=120.0)
    dropped = [
        beam(sp, 5.5, 5.5, 4.01),  # beyond max_range_m
        beam(sp, -0.01, 5.5, 1.0),  # above the highest pitch
        beam(sp, 10.01, 5.5, 1.0),  # below the lowest
        beam(sp, 5.5, -0.01, 1.0),  # left of the fan
        beam(sp, 5.5, 10.01, 1.0),  # right of it
        [-1.0, 0.0, 0.0],  # behind
        [-1.0, 0.5, 0.1],
        [0.0, 1.0, 0.0],  # on the pitch axis
        [0.0, 0.0, 1.0],  # straight up: pitch 90 degrees
        [0.0, 0.0, 0.0],  # r = 0
        [np.nan, 0.0, 0.0],
        [np.inf, 0.0, 0.0],
    ]
    image = project_points(np.array(dropped), sp)
    assert (image == sp.max_range_m).all()
    # The image's outer edges are closed: exactly at the span's ends is the edge pixel.
    edges = np.array([beam(sp, 0.0, 0.0, 1.0), beam(sp, 10.0, 10.0, 2.0)])
    image = project_points(edges, sp)
    assert image[0, 0] == pytest.approx(1.0) and image[-1, -1] == pytest.approx(2.0)
    assert (image < sp.max_range_m).sum() == 2


def test_project_points_rejects_a_non_cloud():
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        project_points(np.zeros((4, 2)), committed_params().scanner)


# -- gaps -----------------------------------------------------------------------------

FP = committed_params().features
SMALL = dataclasses.replace(committed_params().scanner, rows=12, cols=16)


def empty(shape=(12, 16)) -> np.ndarray:
    return np.full(shape, np.nan)


@pytest.mark.parametrize("radius", [1, 2, 3, 4])
def test_a_hole_in_a_surface_is_filled_between_its_neighbours(radius):
    # A sloping surface, ranges rising 1 cm per column and 2 cm per row.
    i, j = np.mgrid[0:12, 0:16]
    surface = 1.0 + 0.02 * i + 0.01 * j
    ranges = surface.copy()
    ranges[5:7, 4 : 4 + radius] = np.nan  # 2 rows, radius columns
    filled = fill_gaps(ranges, SMALL, FP, radius_px=radius)
    hole = np.isnan(ranges)
    assert np.isfinite(filled).all()
    np.testing.assert_array_equal(filled[~hole], ranges[~hole])  # points are kept
    lo = np.nanmin(np.where(hole, np.nan, ranges)[4:8, 3 : 5 + radius])
    hi = np.nanmax(np.where(hole, np.nan, ranges)[4:8, 3 : 5 + radius])
    assert (filled[hole] > lo).all() and (filled[hole] < hi).all()
    np.testing.assert_allclose(filled[hole], surface[hole], atol=1e-12)  # a plane: exact


def test_the_radius_is_respected():
    row = empty()
    row[6] = 2.0  # one row of points, so only the row's line can fill
    for radius in (1, 2, 3, 5):
        gap = row.copy()
        gap[6, 3 : 3 + radius] = np.nan  # a gap radius pixels long: filled
        assert np.isfinite(fill_gaps(gap, SMALL, FP, radius_px=radius)[6]).all()
        gap[6, 3 : 4 + radius] = np.nan  # one longer: not filled at all
        filled = fill_gaps(gap, SMALL, FP, radius_px=radius)
        np.testing.assert_array_equal(np.isnan(filled), np.isnan(gap))
        wider = fill_gaps(gap, SMALL, FP, radius_px=radius + 1)
        assert np.isfinite(wider[6]).all()


@pytest.mark.parametrize("edge", ["right", "bottom"])
def test_nothing_is_extrapolated_from_one_side(edge):
    """A surface that ends (sky beyond it, or the image's bottom rows unseen, as the
    floor under the robot from a raised scanner) is not grown, however many passes."""
    ranges = empty()
    if edge == "right":
        ranges[:, :6] = 1.5 + 0.01 * np.arange(12)[:, None]
    else:
        ranges[:8, :] = 1.5 - 0.01 * np.arange(8)[:, None]
    filled = fill_gaps(ranges, SMALL, FP, radius_px=4, passes=3)
    np.testing.assert_array_equal(np.isnan(filled), np.isnan(ranges))


def test_a_silhouettes_background_gap_is_never_filled_with_the_foreground():
    background, foreground = 3.0, 1.0
    ranges = np.full((12, 16), background)
    ranges[:, :6] = foreground  # an object's edge at column 5
    ranges[4:7, 6:8] = np.nan  # the background beside it unsampled, 3 x 2 pixels
    for radius in (1, 2, 3, 4):
        filled = fill_gaps(ranges, SMALL, FP, radius_px=radius)
        gap = filled[4:7, 6:8]
        assert not (np.abs(gap - foreground) < 0.5).any()
        # Along the silhouette (its columns, gaps 3 long) and the diagonals away from
        # it, the background fills what is in reach; all of it from radius 3 on.
        np.testing.assert_allclose(gap[np.isfinite(gap)], background)
        assert np.isfinite(gap).all() == (radius >= 3)
    # A column wholly unsampled beside the edge: only lines across the edge, not filled.
    ranges[:, 6] = np.nan
    filled = fill_gaps(ranges, SMALL, FP, radius_px=4, passes=2)
    assert np.isnan(filled[:, 6]).all()


def test_between_two_surfaces_the_nearer_is_kept():
    ranges = np.full((12, 16), 2.0)
    ranges[5, :] = np.nan  # an unsampled row through the wall and an object before it
    ranges[:, 8:] = 1.0
    filled = fill_gaps(ranges, SMALL, FP, radius_px=2)
    np.testing.assert_allclose(filled[5, :8], 2.0)
    np.testing.assert_allclose(filled[5, 8:], 1.0)


def test_fill_gaps_rejects_a_radius_below_one():
    with pytest.raises(ValueError, match="radius_px"):
        fill_gaps(empty(), SMALL, FP, radius_px=0)


def raised_scan(world, params: Params, real: RealScanner):
    """(the model's level scan, the raised tilted scanner's cloud in the model's frame)."""
    sp = params.scanner
    level = scanner.scan(world, sp)
    rsp = real.scanner_params(sp)
    seen = RaisedTiltedScanner(world, real.raise_m, real.mount())
    points = scanner.scan_points(scanner.scan(seen, rsp), rsp)
    pose = true_pose(params.robot.scanner_height_m + real.raise_m, real.mount())
    moved = levelling.to_model_frame(points, pose, params.robot)
    return level, pointcloud.drop_robot_body(moved, params.robot)


@pytest.mark.parametrize(
    "real",
    [RealScanner(0.1, 4.0, -3.0, (0.5, 0.5))],
    ids=["10cm-4deg-roll"],
)
def test_a_raised_scanners_cloud_of_a_box_leaves_no_level_hit_empty(world, params, real):
    """Floor and a box: the level scan's hit pixels the raised, tilted scanner's cloud
    leaves empty once filled: dozens with the one-pixel fill, (almost) none now. Not
    counted: what the raised scanner cannot have seen, its span ending inside the
    image's outer pixels and the floor within 25 cm of the 4 m range (one side only)."""
    sp = params.scanner
    world.reset([ObjectSpec("box", size=0.3, x=1.2, y=0.1, yaw_deg=20)])
    level, points = raised_scan(world, params, real)
    inside = ~scanner.miss_mask(level, sp) & (level < sp.max_range_m - 0.25)
    b = pointcloud.FILL_RADIUS_PX
    inside[:b], inside[-b:], inside[:, :b], inside[:, -b:] = False, False, False, False
    ranges = pointcloud.nearest_ranges(points, sp)
    one_pixel = np.isnan(fill_gaps(ranges, sp, params.features, radius_px=1)) & inside
    image, coverage = pointcloud.cloud_image(points, sp, params.features)
    still = scanner.miss_mask(image, sp) & inside
    assert one_pixel.sum() > 40
    assert still.sum() <= 0.0002 * inside.sum(), (still.sum(), one_pixel.sum())
    assert coverage.empty_pixels == np.isnan(fill_gaps(ranges, sp, params.features)).sum()
    # Filled where the level scan hits: near its ranges (the box's and the floor's).
    filled = np.isnan(ranges) & ~still & inside
    assert np.median(np.abs(image[filled] - level[filled])) < 0.02


# -- files ----------------------------------------------------------------------------

WRITERS = {
    "binary.ply": lambda path, pts: write_ply(path, pts, binary=True),
    "ascii.ply": lambda path, pts: write_ply(path, pts, binary=False),
    "binary.pcd": lambda path, pts: write_pcd(path, pts, binary=True),
    "ascii.pcd": lambda path, pts: write_pcd(path, pts, binary=False),
    "cloud.npy": lambda path, pts: np.save(path, pts),
    "xyzi.npy": lambda path, pts: np.save(path, np.column_stack([pts, np.ones(len(pts))])),
}


@pytest.fixture(scope="module")
def scan_and_points(world):
    params = committed_params()
    image = simulated_scan(world, params, 5)
    return params, image, scanner.scan_points(image, params.scanner)


@pytest.mark.parametrize("name", list(WRITERS))
def test_a_cloud_file_gives_the_scan_back(scan_and_points, tmp_path, name):
    params, image, points = scan_and_points
    path = tmp_path / name
    WRITERS[name](path, points)
    np.testing.assert_array_equal(read_point_cloud(path), points)  # full double precision
    assert_same_image(range_image_of(path, params), image, params.scanner)


def test_a_structured_npy_cloud_and_a_range_image_npy(scan_and_points, tmp_path):
    params, image, points = scan_and_points
    cloud = np.zeros(len(points), dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("i", "u1")])
    for k, axis in enumerate("xyz"):
        cloud[axis] = points[:, k]
    np.save(tmp_path / "s.npy", cloud)
    got = range_image_of(tmp_path / "s.npy", params)
    np.testing.assert_array_equal(scanner.miss_mask(got, params.scanner), image >= 4.0)
    np.testing.assert_allclose(got, image, atol=1e-5)  # float32 points: ~1 ulp
    np.save(tmp_path / "r.npy", image)  # (rows, cols): still a range image
    np.testing.assert_array_equal(range_image_of(tmp_path / "r.npy", params), image)


def ply_header(fmt: str, props: str, n: int, extra: str = "") -> bytes:
    return (
        f"ply\nformat {fmt} 1.0\ncomment hand-made\nelement vertex {n}\n{props}{extra}end_header\n"
    ).encode()


POINTS = np.array([[1.0, 0.25, -0.5], [2.0, -0.5, 0.125], [0.5, 0.0, 0.0]])


@pytest.mark.parametrize("endian", ["<", ">"])
def test_binary_ply_with_other_properties_and_elements(tmp_path, endian):
    fmt = "binary_little_endian" if endian == "<" else "binary_big_endian"
    props = (
        "property uchar red\nproperty float32 x\nproperty short s\nproperty float y\n"
        "property double z\nproperty uint8 alpha\nproperty int32 i\n"
    )
    face = "element face 1\nproperty list uchar int vertex_indices\n"
    body = b"".join(struct.pack(f"{endian}BfhfdBi", 7, x, -3, y, z, 255, 9) for x, y, z in POINTS)
    body += struct.pack(f"{endian}Biii", 3, 0, 1, 2)
    path = tmp_path / "extra.ply"
    path.write_bytes(ply_header(fmt, props, 3, face) + body)
    np.testing.assert_allclose(read_point_cloud(path), POINTS)


def test_ascii_ply_with_other_properties_and_crlf(tmp_path):
    props = "property int8 k\nproperty float x\nproperty float y\nproperty float z\n"
    rows = "".join(f"{k} {x} {y} {z}\r\n" for k, (x, y, z) in enumerate(POINTS))
    path = tmp_path / "extra.ply"
    path.write_bytes(
        ply_header("ascii", props, 3, "element face 1\nproperty list uchar int v\n").replace(
            b"\n", b"\r\n"
        )
        + rows.encode()
        + b"3 0 1 2\r\n"
    )
    np.testing.assert_allclose(read_point_cloud(path), POINTS)


def pcd_bytes(fields, sizes, types, counts, n, data, body, width=None, height=1, view=None):
    width = n if width is None else width
    return (
        "# .PCD v0.7\nVERSION 0.7\n"
        f"FIELDS {fields}\nSIZE {sizes}\nTYPE {types}\nCOUNT {counts}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT {view or '0 0 0 1 0 0 0'}\nPOINTS {n}\n"
        f"DATA {data}\n"
    ).encode() + body


def test_binary_pcd_with_other_fields_counts_and_an_organized_shape(tmp_path):
    body = b"".join(
        struct.pack("<HffffIfffb", 1, 0.5, x, y, z, 3, 0.1, 0.2, 0.3, -1) for x, y, z in POINTS
    )
    body = body + body  # 6 points as 3 x 2
    path = tmp_path / "extra.pcd"
    path.write_bytes(
        pcd_bytes("ring intensity x y z rgb normal _", "2 4 4 4 4 4 4 1", "U F F F F U F I",
                  "1 1 1 1 1 1 3 1", 6, "binary", body, width=3, height=2)
    )  # fmt: skip
    np.testing.assert_allclose(read_point_cloud(path), np.vstack([POINTS, POINTS]), atol=1e-7)


def test_ascii_pcd_and_its_viewpoint(tmp_path):
    body = "".join(f"7 {x} {y} {z} 1 2\n" for x, y, z in POINTS).encode()
    path = tmp_path / "a.pcd"
    path.write_bytes(
        pcd_bytes("i x y z n", "4 8 8 8 4", "F F F F F", "1 1 1 1 2", 3, "ascii", body)
    )
    np.testing.assert_allclose(read_point_cloud(path), POINTS)
    # A sensor at (1, 2, 0) yawed 90 degrees left: a point 1 m to its front is at (1, 3, 0).
    s = np.sqrt(0.5)
    body = b"0 1 3 0 0 0\n0 1 2 1 0 0\n"
    path.write_bytes(
        pcd_bytes("i x y z n", "4 8 8 8 4", "F F F F F", "1 1 1 1 2", 2, "ascii", body,
                  view=f"1 2 0 {s} 0 0 {s}")
    )  # fmt: skip
    np.testing.assert_allclose(read_point_cloud(path), [[1, 0, 0], [0, 0, 1]], atol=1e-12)


def truncated_ply(path):
    write_ply(path, POINTS)
    path.write_bytes(path.read_bytes()[:-5])


def ascii_ply_missing_value(path):
    write_ply(path, POINTS, binary=False)
    path.write_bytes(path.read_bytes().replace(b" -0.5\n", b"\n"))


def nan_ply(path):
    write_ply(path, np.vstack([POINTS, [np.nan, 1.0, 1.0]]))


BAD_FILES = [
    ("trunc.ply", truncated_ply, "truncated: the PLY header's elements need at least 72 bytes, the file has 67"),
    ("short.ply", lambda p: write_ply(p, POINTS, binary=False) or p.write_bytes(p.read_bytes()[:-20]), "truncated: the last PLY data line has no line end"),
    ("gap.ply", ascii_ply_missing_value, "row 0: property 'z': early end-of-line"),
    ("nan.ply", nan_ply, "1 of 4 points have NaN or infinite coordinates"),
    ("nan.pcd", lambda p: write_pcd(p, [[1.0, np.nan, 0.0]], binary=False), "1 of 1 points have NaN"),
    ("nan.npy", lambda p: np.save(p, np.array([[1.0, 0.0, np.inf]])), "1 of 1 points have NaN or infinite"),
    ("noz.pcd", lambda p: p.write_bytes(pcd_bytes("x y", "4 4", "F F", "1 1", 1, "ascii", b"1 2\n")), "no PCD field z"),
    ("zip.pcd", lambda p: p.write_bytes(pcd_bytes("x y z", "4 4 4", "F F F", "1 1 1", 1, "binary_compressed", b"\0" * 20)), "binary_compressed holds 0 bytes, the header's fields and POINTS make 12"),
    ("trunc.pcd", lambda p: write_pcd(p, POINTS) or p.write_bytes(p.read_bytes()[:-1]), "truncated: 3 points need 72 bytes"),
    ("count.pcd", lambda p: p.write_bytes(pcd_bytes("x y z", "4 4 4", "F F F", "1 1 1", 2, "ascii", b"1 2 3\n", width=1)), "WIDTH x HEIGHT = 1 but POINTS = 2"),
    ("type.pcd", lambda p: p.write_bytes(pcd_bytes("x y z", "4 4 2", "F F F", "1 1 1", 1, "ascii", b"1 2 3\n")), "field 'z' has unknown TYPE F SIZE 2"),
    ("nodata.pcd", lambda p: p.write_bytes(b"VERSION 0.7\nFIELDS x y z\n"), "no DATA line"),
    ("list.ply", lambda p: p.write_bytes(ply_header("ascii", "property list uchar float x\nproperty float y\nproperty float z\n", 1) + b"1 1 2 3\n"), "vertex property 'x' is a list"),
    ("face.ply", lambda p: p.write_bytes(b"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int v\nelement vertex 0\nproperty float x\nend_header\n"), "no PLY vertex property y z"),
    ("noz.ply", lambda p: p.write_bytes(ply_header("ascii", "property float x\nproperty float y\n", 1) + b"1 2\n"), "no PLY vertex property z"),
    ("fmt.ply", lambda p: p.write_bytes(ply_header("binary_middle_endian", "property float x\n", 0)), "don't understand format 'binary_middle_endian'"),
    ("header.ply", lambda p: p.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 1\n"), "bad PLY file: line 4: early end-of-file"),
    ("notply.ply", lambda p: p.write_bytes(b"\x89PNG\r\n"), "not a PLY file"),
    ("bin.pcd", lambda p: p.write_bytes(b"\xff\xfe\x00garbage\n" * 3), "not a PCD file"),
    ("wide.npy", lambda p: np.save(p, np.zeros((5, 2))), "has shape (5, 2), expected (360, 360), or an (N, 3) point cloud"),
    ("cloud.xyz", lambda p: p.write_text("1 2 3\n"), "unknown input type '.xyz'"),
]  # fmt: skip


@pytest.mark.parametrize(("name", "make", "message"), BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_files_are_one_input_error_line_naming_the_file(params, tmp_path, name, make, message):
    path = tmp_path / name
    make(path)
    with pytest.raises(InputError) as error:
        range_image_of(path, params)
    text = str(error.value)
    assert len(text.splitlines()) == 1 and text.startswith(f"{path}: ")
    assert message in text


def test_read_point_cloud_rejects_other_suffixes_and_missing_files(tmp_path):
    with pytest.raises(InputError, match=r"a\.las: unknown point cloud type '\.las'"):
        read_point_cloud(tmp_path / "a.las")
    with pytest.raises(InputError, match=r"none\.ply: cannot read"):
        read_point_cloud(tmp_path / "none.ply")
    np.save(tmp_path / "image.npy", np.zeros((360, 360)))
    with pytest.raises(InputError, match=r"expected an \(N, 3\) point cloud"):
        read_point_cloud(tmp_path / "image.npy")


def test_writers_reject_a_non_cloud(tmp_path):
    for writer in (write_ply, write_pcd):
        with pytest.raises(ValueError, match=r"\(N, 3\)"):
            writer(tmp_path / "x", np.zeros(3))


# -- traversa predict -----------------------------------------------------------------


def predict_json(capsys, path, model_file):
    code = main(["predict", str(path), "--models", str(model_file), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)["actions"]


@pytest.mark.parametrize("distance_m", [0.8, 3.0])
def test_predict_a_point_cloud(world, model_file, tmp_path, capsys, distance_m):
    p = committed_params()
    x = p.robot.scanner_forward_m + distance_m + 1.0
    world.reset([ObjectSpec("box", size=2.0, x=x, y=0.0)])
    image = scanner.scan(world, p.scanner)
    write_ply(tmp_path / "cloud.ply", scanner.scan_points(image, p.scanner))
    np.save(tmp_path / "image.npy", image)
    rows = predict_json(capsys, tmp_path / "cloud.ply", model_file)
    assert rows == predict_json(capsys, tmp_path / "image.npy", model_file)
    assert rows[0]["afforded"] is (distance_m > 1.5)


def test_predict_a_bad_cloud_is_one_line(model_file, tmp_path, capsys):
    path = tmp_path / "bad.pcd"
    path.write_bytes(pcd_bytes("x y", "4 4", "F F", "1 1", 1, "ascii", b"1 2\n"))
    code = main(["predict", str(path), "--models", str(model_file), "--json"])
    out = capsys.readouterr()
    assert code == 2 and out.out == ""
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "no PCD field z" in lines[0]


def test_a_supersampled_noisy_scan_round_trips_too(world):
    p = committed_params()
    sp = dataclasses.replace(p.scanner, rows=60, cols=60, supersample=2, noise_std_m=0.01)
    world.reset(episodes.sample_scene(np.random.default_rng(9), p.scenes, p.robot))
    image = scanner.scan(world, sp, rng=np.random.default_rng(0))
    assert_same_image(project_points(scanner.scan_points(image, sp), sp), image, sp)
