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
