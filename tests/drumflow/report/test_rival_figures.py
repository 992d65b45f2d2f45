"""drumflow.report.rival_figures: the rivals' figures and table, from a committed stress profile and a failed case."""

from pathlib import Path

import pytest

from drumflow.campaign.rivals import rank_campaign
from drumflow.report import rival_figures
from tests.drumflow.campaign.test_rivals import write_stress_case

PNG = b"\x89PNG\r\n\x1a\n"
COMMITTED = Path(__file__).resolve().parents[3] / "benchmarks" / "results" / "rivals" / "profiles"


@pytest.fixture(scope="module")
def rankings(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rival-figures")
    failed = write_stress_case(folder, "unresolved", resolved_rows=4)
    return rank_campaign([{"case": "h20_omega0.01", "profiles": str(COMMITTED / "h20_omega0.01.csv")},
                          {"case": "unresolved", "profiles": str(failed)}])


@pytest.mark.parametrize("draw", [rival_figures.plot_rival_profiles, rival_figures.plot_mu_of_I,
                                  rival_figures.plot_wall_share])
def test_each_figure_is_a_png_even_with_a_case_that_was_not_compared(rankings, draw, tmp_path):
    draw(rankings, tmp_path / "figure.png")
    assert (tmp_path / "figure.png").read_bytes()[:8] == PNG


def test_the_table_marks_the_best_scores_and_says_why_a_case_was_not_compared(rankings, tmp_path):
    rival_figures.comparison_table(rankings, tmp_path / "comparison.html")
    page = (tmp_path / "comparison.html").read_text()
    # benchmarks/results/rivals/comparison.csv: Bonamy-Mills has the best AIC (33.02) and BIC (35.52) at Omega = 0.01.
    assert "<b>33.02</b>" in page and "<b>35.52</b>" in page
    assert page.count("<b>") == 2
    assert rankings[1].reason and rankings[1].reason.split(";")[0] in page
    for label in rival_figures.LABELS.values():
        assert page.count(f"<td>{label}</td>") == 2  # a row per case
