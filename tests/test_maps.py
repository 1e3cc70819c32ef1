"""gridplan.maps: loading every format, conversions, and a MapError naming the file for bad input."""
import numpy as np
import pytest
import cv2
from hypothesis import given, strategies as st
from PIL import Image

from gridplan.errors import MapError, ParamError
from gridplan.maps import GridMap, default_map_path, load_map

ROS_META = "resolution: 0.1\norigin: [1.0, -2.0, 0.0]\nnegate: {negate}\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


def write_ros(tmp_path, pixels, *, negate=0, mode=None, image_name="m.png", meta=None):
    """Write `pixels` as an image and a ROS YAML beside it; return the YAML path."""
    cv2.imwrite(str(tmp_path / image_name), np.asarray(pixels, dtype=np.uint8))
    text = meta if meta is not None else f"image: {image_name}\n" + ROS_META.format(negate=negate)
    if mode:
        text += f"mode: {mode}\n"
    path = tmp_path / "m.yaml"
    path.write_text(text)
    return path


def test_every_shared_map_loads(shared_map_file, manifest_resolutions, shared_maps):
    """Every map file in ../shared/maps loads, with the resolution its YAML or MANIFEST.md gives."""
    relative = str(shared_map_file.relative_to(shared_maps))
    resolution_m = None if shared_map_file.suffix == ".yaml" else manifest_resolutions.get(relative)
    grid = load_map(shared_map_file, resolution_m=resolution_m)
    assert grid.free.dtype == bool and grid.free.ndim == 2 and grid.free.any()
    if resolution_m is not None:
        assert grid.resolution_m == resolution_m
    assert grid.source == str(shared_map_file)


def test_shared_ros_yaml_reads_slam_convention(shared_maps):
    """254 is free, 205 unknown and 0 occupied under free_thresh 0.196; the YAML's keys are used."""
    grid = load_map(shared_maps / "ros" / "tb3_sandbox.yaml")
    pixels = cv2.imread(str(shared_maps / "ros" / "tb3_sandbox.pgm"), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(grid.free, pixels == 254)
    np.testing.assert_array_equal(grid.unknown, pixels == 205)
    assert grid.resolution_m == 0.05 and grid.origin == (-10.0, -10.0, 0.0)


def test_cell_to_world_follows_ros_convention():
    """Cell (H-1, 0) is the lower-left pixel: its centre is origin + res/2."""
    grid = GridMap.from_array(np.ones((4, 3), bool), resolution_m=0.5, origin=(10.0, 20.0))
    np.testing.assert_allclose(grid.cell_to_world((3, 0)), [10.25, 20.25])
    np.testing.assert_allclose(grid.cell_to_world([[0, 2], [3, 0]]), [[11.25, 21.75], [10.25, 20.25]])
    np.testing.assert_array_equal(grid.world_to_cell([[10.01, 20.01], [11.49, 21.99]]), [[3, 0], [0, 2]])
    assert not grid.contains((4, 0)) and grid.contains((3, 2))


@given(
    h=st.integers(1, 500), w=st.integers(2, 500), res=st.floats(0.001, 10.0),
    ox=st.floats(-1e4, 1e4), oy=st.floats(-1e4, 1e4), data=st.data(),
)
def test_world_cell_round_trip(h, w, res, ox, oy, data):
    """world_to_cell(cell_to_world(rc)) == rc for every cell, any resolution and origin."""
    grid = GridMap.from_array(np.ones((h, w), bool), resolution_m=res, origin=(ox, oy, 0.0))
    rc = np.array([[data.draw(st.integers(0, h - 1)), data.draw(st.integers(0, w - 1))] for _ in range(5)])
    np.testing.assert_array_equal(grid.world_to_cell(grid.cell_to_world(rc)), rc)


def test_gridmap_is_frozen_copy():
    """The map copies its array and makes it read-only."""
    free = np.ones((2, 2), bool)
    grid = GridMap.from_array(free)
    free[0, 0] = False
    assert grid.free.all() and not grid.free.flags.writeable
    with pytest.raises(Exception):
        grid.resolution_m = 1.0
    assert grid.resolution_m == 0.05 and grid.origin == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(free=np.zeros((3, 3), bool)), "no free cell"),
        (dict(free=np.ones((1, 1), bool)), "1 cell"),
        (dict(free=np.ones(4, bool)), "2-D"),
        (dict(free=np.full((2, 2), 7)), "bools"),
        (dict(free=np.ones((2, 2), bool), resolution_m=0), "resolution"),
        (dict(free=np.ones((2, 2), bool), resolution_m=float("nan")), "resolution"),
        (dict(free=np.ones((2, 2), bool), origin=(0, 0, 0, 0)), "origin"),
    ],
)
def test_from_array_rejects_bad_input(kwargs, match):
    with pytest.raises(MapError, match=match):
        GridMap.from_array(**kwargs)


def test_trinary_thresholds(tmp_path):
    """p = (255 - v) / 255: 0 occupied, 128 and 205 unknown, 254 free."""
    grid = load_map(write_ros(tmp_path, [[0, 128, 205, 254]]))
    assert grid.free.tolist() == [[False, False, False, True]]
    assert grid.unknown.tolist() == [[False, True, True, False]]
    assert grid.resolution_m == 0.1 and grid.origin == (1.0, -2.0, 0.0)


def test_trinary_negate(tmp_path):
    """negate 1: p = v / 255, so black is free and white occupied."""
    grid = load_map(write_ros(tmp_path, [[0, 128, 205, 254]], negate=1))
    assert grid.free.tolist() == [[True, False, False, False]]
    assert grid.unknown.tolist() == [[False, True, False, False]]


def test_trinary_averages_alpha_in(tmp_path):
    """In trinary mode a transparent white pixel averages to 191: p = 0.25, unknown."""
    rgba = np.array([[[255, 255, 255, 255], [255, 255, 255, 0]]], np.uint8)
    grid = load_map(write_ros(tmp_path, rgba, mode="trinary"))
    assert grid.free.tolist() == [[True, False]] and grid.unknown.tolist() == [[False, True]]


def test_scale_mode_transparent_is_unknown_and_grades_are_blocked(tmp_path):
    """scale: alpha not averaged; non-opaque unknown; between thresholds neither free nor unknown."""
    rgba = np.array([[[254, 254, 254, 255], [254, 254, 254, 100], [128, 128, 128, 255], [0, 0, 0, 255]]], np.uint8)
    grid = load_map(write_ros(tmp_path, rgba, mode="scale"))
    assert grid.free.tolist() == [[True, False, False, False]]
    assert grid.unknown.tolist() == [[False, True, False, False]]


def test_raw_mode_is_occupancy_percent(tmp_path):
    """raw: grey value = percent occupied; > 100 unknown; below 100 * free_thresh free."""
    grid = load_map(write_ros(tmp_path, [[0, 19, 20, 100, 101, 255]], mode="raw"))
    assert grid.free.tolist() == [[True, True, False, False, False, False]]
    assert grid.unknown.tolist() == [[False, False, False, False, True, True]]


def test_yaml_image_path_relative_to_yaml_folder(tmp_path):
    (tmp_path / "img").mkdir()
    meta = "image: img/m.pgm\n" + ROS_META.format(negate=0)
    cv2.imwrite(str(tmp_path / "img" / "m.pgm"), np.full((2, 3), 254, np.uint8))
    (tmp_path / "sub").mkdir()
    path = tmp_path / "sub" / "m.yaml"
    path.write_text(meta.replace("img/", "../img/"))
    assert load_map(path).free.all()


def test_resolution_and_origin_overrides(tmp_path):
    grid = load_map(write_ros(tmp_path, [[254, 254]]), resolution_m=0.25, origin=(3, 4))
    assert grid.resolution_m == 0.25 and grid.origin == (3.0, 4.0, 0.0)


def test_bare_grey_image_threshold(tmp_path):
    """Bare image: free = grey >= 250 by default, settable; resolution 0.05 by default."""
    path = tmp_path / "plan.png"
    cv2.imwrite(str(path), np.array([[0, 200, 249, 250, 255]], np.uint8))
    grid = load_map(path)
    assert grid.free.tolist() == [[False, False, False, True, True]]
    assert grid.resolution_m == 0.05 and grid.unknown is None
    assert load_map(path, free_threshold=200).free.tolist() == [[False, True, True, True, True]]


def test_bare_colour_alpha_16bit_and_1bit_images(tmp_path):
    cv2.imwrite(str(tmp_path / "c.bmp"), np.array([[[255, 255, 255], [255, 255, 0]]], np.uint8))
    assert load_map(tmp_path / "c.bmp").free.tolist() == [[True, False]]
    rgba = np.array([[[255, 255, 255, 255], [255, 255, 255, 0]]], np.uint8)
    cv2.imwrite(str(tmp_path / "a.png"), rgba)
    assert load_map(tmp_path / "a.png").free.tolist() == [[True, False]]
    cv2.imwrite(str(tmp_path / "d.png"), np.array([[65535, 1000]], np.uint16))
    assert load_map(tmp_path / "d.png").free.tolist() == [[True, False]]
    Image.fromarray(np.array([[True, False, True]])).convert("1").save(tmp_path / "b.png")
    assert load_map(tmp_path / "b.png").free.tolist() == [[True, False, True]]


def test_movingai_map(tmp_path):
    path = tmp_path / "g.map"
    path.write_text("type octile\nheight 2\nwidth 3\nmap\n.@G\nTW.\n")
    grid = load_map(path)
    assert grid.free.tolist() == [[True, False, True], [False, False, True]]
    assert grid.resolution_m == 1.0
    assert load_map(path, resolution_m=0.5).resolution_m == 0.5


@pytest.mark.parametrize("kwargs", [dict(resolution_m=0), dict(resolution_m="0.05"), dict(origin=(1,)), dict(origin=(0, float("inf")))])
def test_bad_keyword_values_raise_paramerror(tmp_path, kwargs):
    cv2.imwrite(str(tmp_path / "p.png"), np.full((2, 2), 255, np.uint8))
    with pytest.raises(ParamError, match=next(iter(kwargs))):
        load_map(tmp_path / "p.png", **kwargs)


def test_free_threshold_only_for_bare_images(tmp_path):
    with pytest.raises(ParamError, match="bare images"):
        load_map(write_ros(tmp_path, [[254, 254]]), free_threshold=200)
    cv2.imwrite(str(tmp_path / "p.png"), np.full((2, 2), 255, np.uint8))
    with pytest.raises(ParamError, match="free_threshold"):
        load_map(tmp_path / "p.png", free_threshold=300)


def _bad_files(tmp_path):
    """(name, path) of one broken input per problem the loader must report."""
    good_png = cv2.imencode(".png", np.full((4, 4), 255, np.uint8))[1].tobytes()
    cv2.imwrite(str(tmp_path / "ok.png"), np.full((4, 4), 255, np.uint8))
    meta = {k: v for k, v in (line.split(": ", 1) for line in ("image: ok.png\n" + ROS_META.format(negate=0)).splitlines())}

    def yaml_file(name, **changes):
        lines = [f"{k}: {v}" for k, v in {**meta, **changes}.items() if v is not None]
        (tmp_path / name).write_text("\n".join(lines) + "\n")
        return tmp_path / name

    cases = {
        "missing file": tmp_path / "nope.png",
        "directory": tmp_path,
        "zero bytes": tmp_path / "empty.png",
        "truncated png": tmp_path / "trunc.png",
        "text named png": tmp_path / "text.png",
        "one pixel": tmp_path / "one.png",
        "zero pixels": tmp_path / "zero.pgm",
        "all blocked": tmp_path / "black.png",
        "not yaml": tmp_path / "bad.yaml",
        "yaml not a mapping": tmp_path / "list.yaml",
        "missing image": yaml_file("noimage.yaml", image="gone.png"),
        "unknown mode": yaml_file("mode.yaml", mode="fancy"),
        "resolution zero": yaml_file("res0.yaml", resolution="0"),
        "resolution negative": yaml_file("resneg.yaml", resolution="-0.05"),
        "resolution text": yaml_file("restext.yaml", resolution="fine"),
        "threshold above 1": yaml_file("th1.yaml", occupied_thresh="1.5"),
        "threshold below 0": yaml_file("th0.yaml", free_thresh="-0.1"),
        "free above occupied": yaml_file("th2.yaml", free_thresh="0.8"),
        "negate 2": yaml_file("neg.yaml", negate="2"),
        "origin short": yaml_file("orig.yaml", origin="[1]"),
        "image a directory": yaml_file("imgdir.yaml", image="."),
        "movingai header": tmp_path / "bad.map",
        "movingai short": tmp_path / "short.map",
    }
    for key in meta:
        cases[f"missing key {key}"] = yaml_file(f"no_{key}.yaml", **{key: None})
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "trunc.png").write_bytes(good_png[: len(good_png) // 2])
    (tmp_path / "text.png").write_text("this is not an image\n")
    cv2.imwrite(str(tmp_path / "one.png"), np.full((1, 1), 255, np.uint8))
    (tmp_path / "zero.pgm").write_bytes(b"P5\n0 0\n255\n")
    cv2.imwrite(str(tmp_path / "black.png"), np.zeros((5, 5), np.uint8))
    (tmp_path / "bad.yaml").write_text("image: [unclosed\n  resolution: : 0.05\n")
    (tmp_path / "list.yaml").write_text("- image\n- resolution\n")
    (tmp_path / "bad.map").write_text("hello\nworld\n")
    (tmp_path / "short.map").write_text("type octile\nheight 3\nwidth 2\nmap\n..\n")
    return cases


def test_bad_inputs_raise_maperror_naming_the_file(tmp_path):
    """Each broken input raises MapError with a one-line message that names the file."""
    for name, path in _bad_files(tmp_path).items():
        with pytest.raises(MapError) as info:
            load_map(path)
        message = str(info.value)
        assert str(path) in message and "\n" not in message, (name, message)


@pytest.mark.parametrize(
    "name, expected",
    [
        ("missing key resolution", "resolution"),
        ("missing key negate", "negate"),
        ("missing image", "gone.png"),
        ("unknown mode", "fancy"),
        ("free above occupied", "above"),
        ("all blocked", "no free cell"),
        ("one pixel", "1 pixel"),
        ("truncated png", "not a readable image"),
    ],
)
def test_bad_input_message_names_the_problem(tmp_path, name, expected):
    with pytest.raises(MapError, match=expected):
        load_map(_bad_files(tmp_path)[name])
