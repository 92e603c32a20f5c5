"""Row-wise cross products used by look_at and level_up."""

from __future__ import annotations

import numpy as np

from viewplan.geometry.transforms import cross_rows


def test_cross_rows_is_numpys_cross_bit_for_bit_and_perpendicular():
    rng = np.random.default_rng(3)
    for rows in (1, 2, 5, 300):
        a, b = rng.normal(size=(rows, 3)), rng.normal(size=(rows, 3))
        product = cross_rows(a, b)
        np.testing.assert_array_equal(product, np.cross(a, b))
        np.testing.assert_allclose(np.einsum("ij,ij->i", product, a), 0.0, atol=1e-12)
        one = np.broadcast_to(a[0], b.shape)  # a broadcast row, as level_up passes it
        np.testing.assert_array_equal(cross_rows(one, b), np.cross(a[0], b))
    x, y = np.eye(3)[[0]], np.eye(3)[[1]]
    np.testing.assert_array_equal(cross_rows(x, y), [[0.0, 0.0, 1.0]])  # right-handed
