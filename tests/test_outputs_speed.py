"""Issue 25: the cheaper outputs draw the same pictures: the map layer's blocks are the mean of
their cells' colours, the page's pyramid levels are the mean or the maximum of 2 x 2 blocks, and
its tiles decode to the same pixels."""
import base64

import cv2
import numpy as np
import pytest

from gridplan.maps import GridMap
from gridplan.plot import REACHABLE_ALPHA, REACHABLE_RGB, map_image
from gridplan.viewer import _halve, _png


def _reference_blocks(grid, reachable, f):
    """Each block's mean colour from the cells' unrounded colours, one block at a time."""
    grey = np.where(grid.free, 1.0, 0.25)
    if grid.unknown is not None:
        grey[grid.unknown] = 0.6
    colour = grey[..., None] * np.ones(3)
    tinted = (1 - REACHABLE_ALPHA) * colour + REACHABLE_ALPHA * np.asarray(REACHABLE_RGB)
    colour = np.where(reachable[..., None], tinted, colour) * 255
    H, W = grid.shape
    out = np.zeros((-(-H // f), -(-W // f), 3))
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = colour[i * f:(i + 1) * f, j * f:(j + 1) * f].reshape(-1, 3).mean(axis=0)
    return out


@pytest.mark.parametrize("f", [2, 3, 5])
def test_map_image_blocks_are_the_mean_of_their_cells(f):
    rng = np.random.default_rng(f)
    free = rng.random((23, 31)) < 0.6
    unknown = ~free & (rng.random(free.shape) < 0.5)
    grid = GridMap(free=free, resolution_m=0.1, unknown=unknown)
    reachable = free & (rng.random(free.shape) < 0.7)
    mark = np.zeros_like(free)
    mark[22, 30] = mark[4, 4] = True
    image = map_image(grid, reachable=reachable, marks=[(mark, (1.0, 0.0, 0.0))], factor=f)
    want = _reference_blocks(grid, reachable, f)
    assert image.shape == (*want.shape[:2], 4) and (image[..., 3] == 255).all()
    marked = np.zeros(want.shape[:2], bool)
    marked[22 // f, 30 // f] = marked[4 // f, 4 // f] = True
    assert (image[marked, :3] == (255, 0, 0)).all()
    # the float sums of the two ways may differ by an ulp at a half: one grey level at most
    assert np.abs(image[~marked, :3].astype(float) - want[~marked]).max() <= 0.5 + 1e-6
    assert (image[~marked, :3] == np.rint(want[~marked])).mean() > 0.99
    plain = map_image(grid, factor=f)                         # no tint: the mean grey
    assert (plain[..., 0] == plain[..., 2]).all()


@pytest.mark.parametrize("shape", [(6, 8), (7, 9), (1, 3)])
def test_halving_is_the_mean_or_the_maximum_of_each_block(shape):
    image = np.random.default_rng(0).integers(0, 256, shape, dtype=np.uint8)
    padded = np.pad(image, ((0, shape[0] % 2), (0, shape[1] % 2)), mode="edge").astype(int)
    blocks = padded.reshape(padded.shape[0] // 2, 2, padded.shape[1] // 2, 2)
    assert (_halve(image, keep_any=True) == blocks.max(axis=(1, 3))).all()
    assert np.abs(_halve(image, keep_any=False) - blocks.mean(axis=(1, 3))).max() <= 0.5 + 1e-9


def test_a_tile_decodes_to_its_pixels():
    tile = np.zeros((300, 200), np.uint8)
    tile[50:250, 20:180] = 255
    tile[::7, ::3] = 2
    decoded = cv2.imdecode(np.frombuffer(base64.b64decode(_png(tile)), np.uint8), cv2.IMREAD_UNCHANGED)
    assert decoded.dtype == np.uint8 and (decoded == tile).all()


def test_specks_and_skips_as_with_the_statistics_pass():
    """The map stage's cheaper calls give what the slower ones gave: specks (blocked components
    under the size touching no border) and the march's Chebyshev skips."""
    from scipy import ndimage

    from gridplan.cleanup import transparent_specks
    from gridplan.los import _padded, pad_blocked

    rng = np.random.default_rng(7)
    for _ in range(20):
        free = rng.random((rng.integers(2, 40), rng.integers(2, 40))) < rng.uniform(0.3, 0.9)
        blocked = (~free).view(np.uint8)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(blocked, connectivity=8, ltype=cv2.CV_32S)
        x, y, w, h, area = stats.T
        speck = (x > 0) & (y > 0) & (x + w < free.shape[1]) & (y + h < free.shape[0]) & (area < 5)
        speck[0] = False
        mask, count = transparent_specks(free, 5)
        assert count == speck.sum() and (mask == speck[labels]).all()
        padded = _padded(free)
        want = np.where(padded, np.maximum(ndimage.distance_transform_cdt(padded, metric="chessboard") - 1, 1), 0)
        skip, skip_t = pad_blocked(free)
        assert skip.dtype == np.int32 and (skip == want).all() and (skip_t == want.T).all()
