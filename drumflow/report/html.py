"""HTML helpers of the report: small self-contained pages of tables, which the Snakemake report embeds."""

import html
import math

import numpy as np

from drumflow_base.io import atomic_open

__all__ = ["format_number", "format_pm", "html_table", "write_fragment", "write_page"]

TABLE_CSS = (
    "body{font-family:sans-serif;font-size:14px;margin:12px}"
    "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
    "th{background:#eee}td:first-child,th:first-child{text-align:left}caption{font-weight:bold;margin:6px}"
    "p{max-width:60em}"
)
"""The style of every table page."""


def write_page(path, title: str, body: str) -> None:
    """Write one self-contained HTML page with `body` (already HTML) to `path`, atomically."""
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{TABLE_CSS}</style></head><body>{body}</body></html>\n")
    with atomic_open(path) as handle:
        handle.write(page)


def write_fragment(path, body: str) -> None:
    """Write an HTML fragment (no ``<html>`` or ``<head>``) to `path`, atomically, as ASCII.

    The report's front page takes it in with a ``.. raw:: html`` directive
    (workflow/report/workflow.rst), whatever encoding docutils reads it in:
    every other character is written as a character reference.
    """
    with atomic_open(path) as handle:
        handle.write(body.encode("ascii", "xmlcharrefreplace").decode("ascii") + "\n")


def format_number(value, digits: int = 4) -> str:
    """A number for a table cell: `digits` significant digits, a dash for None or a non-finite value."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "&ndash;"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(value)
    if isinstance(value, (float, np.floating)):
        return f"{value:.{digits}g}"
    return html.escape(str(value))


def format_pm(value, err, digits: int = 3) -> str:
    """``value +- err`` for a table cell, or the value alone without an error."""
    if value is None:
        return "&ndash;"
    if err is None:
        return format_number(value, digits)
    return f"{value:.{digits}g} &plusmn; {err:.2g}"


def html_table(rows: list[list], header: list[str], caption: str = "") -> str:
    """An HTML table of `rows` (cells already HTML) under `header`."""
    head = "".join(f"<th>{h}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    cap = f"<caption>{caption}</caption>" if caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
