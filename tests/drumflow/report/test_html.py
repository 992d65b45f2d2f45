"""drumflow.report.html: table cells and pages."""

from drumflow.report.html import format_number, format_pm, html_table, write_page


def test_numbers_and_errors_in_cells():
    assert format_number(None) == "&ndash;" and format_number(float("nan")) == "&ndash;"
    assert format_number(3) == "3" and format_number(0.123456) == "0.1235" and format_number("<a>") == "&lt;a&gt;"
    assert format_pm(1.23456, 0.0123) == "1.23 &plusmn; 0.012" and format_pm(None, 1.0) == "&ndash;"


def test_a_page_is_whole_and_self_contained(tmp_path):
    body = html_table([["a", "1"]], ["name", "value"], caption="t")
    write_page(tmp_path / "p.html", "T <x>", body)
    page = (tmp_path / "p.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert "<title>T &lt;x&gt;</title>" in page and "<caption>t</caption>" in page and "<td>1</td>" in page
