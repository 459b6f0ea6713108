"""The sweep sections of the cart-pole and Erdem studies (issue 13)."""

import re
import shutil

import numpy as np
import pytest

from sdrekit.studies import cartpole_roa, erdem_maps
from sdrekit.studies.report import Report

pytest.importorskip("xarray")


@pytest.mark.slow
def test_cartpole_recovery_regions(tmp_path):
    found = cartpole_roa.maps(7, t_final=6.0)
    assert list(found) == ["LQR", "SDRE", "MET-SDRE"]
    for roa in found.values():
        conv = roa.data.converged
        assert bool(conv.sel(phi=0.0, w=0.0))                   # the origin recovers
        assert not conv.sel(phi=np.radians(30), w=3.0)           # leaning and falling: lost
        # the map is symmetric: (phi, w) -> (-phi, -w) is the model's symmetry
        np.testing.assert_array_equal(conv.values, conv.values[::-1, ::-1])
        assert 0 < cartpole_roa.largest_from_rest(roa) < 30
    assert found["MET-SDRE"].data.zone_fraction.max() > 0
    report = Report("cartpole", tmp_path)
    cartpole_roa.section(report, fast=True)
    text = report.write().read_text()
    assert "Recovery regions in (phi0, w0)" in text and (tmp_path / "roa_phi_w.png").exists()
    if shutil.which("gcc"):   # the SDRE's float C code, mapped beside the double one
        assert "| SDRE, C float |" in text
        same = re.search(r"agrees with the double SDRE on (\d+) of the 121", text)
        assert same and int(same.group(1)) >= 115   # float rounding may flip a border state


@pytest.mark.slow
def test_erdem_cost_ratio_maps(tmp_path):
    report = Report("erdem", tmp_path)
    erdem_maps.section(report, fast=True)
    text = report.write().read_text()
    assert "| A3 | 100.0 % | 1.0" in text          # A3 is the HJB optimum: J / V = 1
    assert "alpha = (0 A1, 0 A2, 1 A3)" in text
    assert (tmp_path / "erdem_cost_ratio_maps.png").exists()
