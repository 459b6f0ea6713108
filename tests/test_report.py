"""The report builder: tables that render, statuses, claims, the consolidated index."""

import pytest
from _markdown_tables import assert_tables_render, parsed_tables

from sdrekit.studies.claims import CLAIMS
from sdrekit.studies.index import claim_rows, write_index
from sdrekit.studies.report import Comparison, Report, Status, markdown_table, status_counts


def test_cells_with_pipes_and_newlines_keep_the_table_shape():
    text = markdown_table(["quantity", "|diff|", "||(dA/dx) x|| / ||J||"],
                          [("max |u|", 1e-9, "a\nb"), ("x | y", complex(1, -2), float("inf"))])
    assert parsed_tables(text) == [[3, 3, 3]]
    assert "\\|diff\\|" in text and "inf" in text and "1.0000 - 2.0000i" in text
    with pytest.raises(ValueError, match="row 0 has 2 cells, the header 3"):
        markdown_table(["a", "b", "c"], [(1, 2)])


def test_comparison_status_follows_tolerance_unless_given():
    assert Comparison("p", 1.0, 1.0 + 1e-6, 1e-5).status is Status.MATCH
    assert Comparison("p", 1.0, 1.1, 1e-5).status is Status.DIFFERS
    erratum = Comparison("f0", 52.6, 53.19, 0.05, status=Status.REFUTED, reason="table")
    assert erratum.status is Status.REFUTED and not erratum.ok
    assert Comparison("nan", 1.0, float("nan"), 1.0).status is Status.DIFFERS


def test_catalogue_has_every_checkable_claim_once():
    # the audit of the thesis found 80 checkable claims; the catalogue splits figs 3.5-3.10
    assert len(CLAIMS) >= 80
    assert len({(c.place, c.claim) for c in CLAIMS.values()}) == len(CLAIMS)
    assert {c.study for c in CLAIMS.values()} == {"erdem", "parametrizations", "double-pendulum",
                                                  "cartpole", "feeder", "weighing"}


def test_claims_headline_and_index(tmp_path):
    report = Report("Erdem", tmp_path / "erdem", name="erdem")
    report.compare([Comparison("P11 |x|", 2.6372, 2.63721, 1e-4, "(4.8)")])
    report.claim("eq48-P", "2.6372", evidence=report.comparisons)
    report.claim("gramian-spd", "singular at (1, 0)", Status.REFUTED, "A3 is singular")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    report.figure(fig, "line", "a | line")
    with pytest.raises(KeyError, match="unknown thesis claim 'nope'"):
        report.claim("nope", "x", Status.MATCH)
    with pytest.raises(ValueError, match="give a status or the evidence"):
        report.claim("eq49-P", "x")
    counts = report.counts()
    mine = sum(c.study == "erdem" for c in CLAIMS.values())
    assert counts[Status.MATCH] == 1 and counts[Status.REFUTED] == 1
    assert counts[Status.NOT_COVERED] == mine - 2
    text = report.write().read_text()
    assert f"{mine} thesis claims: 1 match, 0 differ, 1 refuted" in text
    assert_tables_render(text)
    md, page = write_index([report], tmp_path)
    index = md.read_text()
    assert_tables_render(index, "index.md")
    rows = claim_rows([report])
    assert len(rows) == len(CLAIMS)
    assert status_counts(f.status for _, _, f in rows if f) == status_counts(
        [Status.MATCH, Status.REFUTED])
    assert "study 'cartpole' not run" in index
    html = page.read_text()
    assert "<table>" in html and html.count('<img src="data:image/png;base64,') == 1


def test_index_relinks_figures_whose_caption_holds_brackets():
    from sdrekit.studies.index import _relink

    text = "![J / V over x0 in [-3, 3]^2](maps.png), [data](d.csv), ![web](https://x/y.png)"
    assert _relink(text, "erdem") == (
        "![J / V over x0 in [-3, 3]^2](erdem/maps.png), [data](erdem/d.csv), "
        "![web](https://x/y.png)")


def test_a_section_needing_a_missing_extra_says_so_and_is_skipped(tmp_path):
    report = Report("t", tmp_path)
    assert report.lacks("sdrekit_no_such_module", "sweep", "Maps")
    assert not report.lacks("numpy", "sweep", "Present")
    text = report.write().read_text()
    assert "## Maps" in text and "pip install sdrekit[sweep]" in text and "Present" not in text
