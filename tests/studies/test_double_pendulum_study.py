from sdrekit.studies import run_study, studies


def test_double_pendulum_study(tmp_path):
    assert "double-pendulum" in studies()
    report = run_study("double-pendulum", tmp_path, fast=True)
    ok, total = report.passed
    assert total == 3 and ok == total
    text = (tmp_path / "double-pendulum" / "report.md").read_text()
    assert "SDCMismatchError" in text and "rows [2, 3]" in text
    assert "(3.13) with d -> -d in A" in text
    assert len(report.figures) == 2 and all(p.stat().st_size > 10_000 for p in report.figures)
