"""Smoke test of `sdrekit reproduce feeder` in its fast mode."""

from sdrekit.studies import run_study


def test_feeder_study_fast(tmp_path):
    report = run_study("feeder", tmp_path, fast=True)
    text = (tmp_path / "feeder" / "report.md").read_text()
    assert "Bang-off amplitude control" in text and "Appendix B firmware" in text
    assert {p.name for p in report.figures} == {"fig5_4_bandpass.png", "fig5_5_displacement.png",
                                                "fig5_6_frequency.png"}
    assert all(p.exists() for p in report.figures)
    by_name = {c.quantity: c for c in report.comparisons}
    assert by_name["amplitude, observer in the loop [mm]"].ok
    assert by_name["max |H_(5.6) - H_scipy| over 0.5-499.5 Hz"].ok
    assert not by_name["w0 = 2 pi f0 [rad/s]"].ok     # Table 5.1's f0 and w0 disagree
