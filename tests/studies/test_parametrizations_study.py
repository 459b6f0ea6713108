from sdrekit.studies import run_study, studies


def test_parametrizations_study_reproduces_the_thesis_values(tmp_path):
    assert "parametrizations" in studies()
    report = run_study("parametrizations", tmp_path, fast=True)
    ok, total = report.passed
    assert total == 30 and ok == total
    text = (tmp_path / "parametrizations" / "report.md").read_text()
    for needle in ("(3.9)", "zero-sum (3.5)", "§3.3.1", "rank order A3 > A2 > A1"):
        assert needle in text
    names = {p.stem for p in report.figures}
    assert {"fig3_2_det_A", "fig3_4_eig2_A", "fig3_5_det_A2_closed_loop",
            "fig3_10_eig2_A3_closed_loop"} <= names
    assert len(report.figures) == 9 and all(p.stat().st_size > 10_000 for p in report.figures)
