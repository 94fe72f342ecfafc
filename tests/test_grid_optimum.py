"""The optimum finder (sphstudy.study.grid_optimum) on synthetic curves and tables."""
import numpy as np
import pytest
import xarray as xr

from sphstudy.study.grid_optimum import grid_minimum, optimum_frame, with_optimum, zero_crossings


def test_zero_crossings_of_synthetic_curves():
    h = np.round(np.arange(0.8, 2.01, 0.1), 10)
    np.testing.assert_allclose(zero_crossings(h, 2.5 * (h - 1.234)), [1.234], rtol=1e-12)
    # Two sign changes, one of them on a grid point; a failed (NaN) point is stepped over.
    e = (h - 1.0) * (h - 1.55)
    e[3] = np.nan
    found = zero_crossings(h, e)
    assert found[0] == 1.0 and abs(found[1] - 1.55) < 0.01 and len(found) == 2
    assert grid_minimum(h, np.abs(h - 1.28)) == (1.3, pytest.approx(0.02))
    assert np.isnan(grid_minimum(h, np.full(h.size, np.nan))[0])


def test_optimum_on_a_table_per_resolution_and_ghost_setting():
    h = np.array([0.8, 1.0, 1.2, 1.25, 1.3, 1.5])
    roots = {(21, False): 1.1, (21, True): 1.27, (41, False): 1.45, (41, True): 1.26}
    error = np.array([[[[h_ - roots[n, g] for _ in range(2)] for g in (False, True)] for h_ in h]
                      for n in (21, 41)])
    table = xr.Dataset({"centre_error": (("n", "h_over_dx", "ghost", "time"), error)},
                       coords={"n": [21, 41], "h_over_dx": h, "ghost": [False, True], "time": [4.0, 8.0]})
    table = with_optimum(table)
    for (n, g), root in roots.items():
        assert float(table.h_zero_crossing.sel(n=n, ghost=g)[0]) == pytest.approx(root)
        assert float(table.h_opt_grid.sel(n=n, ghost=g)) == h[np.argmin(np.abs(h - root))]
    rows = optimum_frame(table)
    assert len(rows) == 8 and set(rows.kind) == {"grid minimum", "zero crossing"}
