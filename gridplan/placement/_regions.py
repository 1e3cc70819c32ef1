"""Connected regions of a mask, kept as bounding-box crops (BP covers them one by one).

>>> import numpy as np
>>> m = np.zeros((4, 6), bool); m[0, :2] = True; m[3, 4:] = True
>>> [(r.r0, r.c0, r.area) for r in components(m)]
[(0, 0, 2), (3, 4, 2)]
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass
class Region:
    """An 8-connected set of cells: ``mask`` is its bounding box, whose top-left is (r0, c0)."""

    r0: int
    c0: int
    mask: np.ndarray
    connected_at: int = -1  # changes logged when the mask was last one component (-1: unknown)

    @property
    def area(self) -> int:
        return int(np.count_nonzero(self.mask))

    @property
    def box(self) -> tuple[slice, slice]:
        h, w = self.mask.shape
        return slice(self.r0, self.r0 + h), slice(self.c0, self.c0 + w)

    def cells(self) -> np.ndarray:
        """Map cells (int (n, 2)) of the region."""
        return np.argwhere(self.mask) + (self.r0, self.c0)

    def full(self, shape) -> np.ndarray:
        """The region as a bool mask of the whole map."""
        out = np.zeros(shape, dtype=bool)
        out[self.box] = self.mask
        return out


def components(mask: np.ndarray, r0: int = 0, c0: int = 0) -> list[Region]:
    """The 8-connected components of ``mask`` (its top-left cell is map cell (r0, c0))."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(np.ascontiguousarray(mask).view(np.uint8), connectivity=8, ltype=cv2.CV_32S)
    out = []
    for i in range(1, n):
        x, y, w, h = stats[i, :4]
        out.append(Region(r0 + int(y), c0 + int(x), labels[y : y + h, x : x + w] == i))
    return out


def still_one(region: Region, boxes, margin: int) -> bool:
    """Whether ``region.mask``, one 8-connected component before the cells it lost in ``boxes``
    (map ``(r0, r1, c0, c1)``) were taken out, is so still: True when its cells next to the
    boxes are joined within the boxes grown by ``margin`` (each part of a split has such a
    cell: the old component's paths left it through a removed cell). False: not known.

    >>> m = np.ones((3, 40), bool); m[:, 20] = False  # column 20 was taken out
    >>> still_one(Region(0, 0, m), [(0, 3, 20, 21)], 2), still_one(Region(0, 0, m[:2]), [(2, 3, 0, 5)], 2)
    (False, True)
    """
    h, w = region.mask.shape
    near, grown = [], []
    for r0, r1, c0, c1 in boxes:
        r0, r1, c0, c1 = r0 - region.r0, r1 - region.r0, c0 - region.c0, c1 - region.c0
        box = (max(r0 - 1, 0), min(r1 + 1, h), max(c0 - 1, 0), min(c1 + 1, w))
        if box[0] >= box[1] or box[2] >= box[3] or not region.mask[box[0]:box[1], box[2]:box[3]].any():
            continue  # the region has no cell next to this box
        near.append(box)
        grown.append((max(r0 - margin, 0), min(r1 + margin, h), max(c0 - margin, 0), min(c1 + margin, w)))
    if not near:
        return bool(region.mask.any())
    a0, a1 = min(b[0] for b in grown), max(b[1] for b in grown)
    b0, b1 = min(b[2] for b in grown), max(b[3] for b in grown)
    if (a1 - a0) * (b1 - b0) * 4 > h * w:
        return False  # as dear as the whole region's components
    sub = np.ascontiguousarray(region.mask[a0:a1, b0:b1]).view(np.uint8)
    _, labels = cv2.connectedComponents(sub, connectivity=8, ltype=cv2.CV_32S)
    found = np.concatenate([labels[r0 - a0:r1 - a0, c0 - b0:c1 - b0].ravel() for r0, r1, c0, c1 in near])
    found = np.unique(found[found > 0])
    return len(found) == 1 or (len(found) == 0 and bool(region.mask.any()))
