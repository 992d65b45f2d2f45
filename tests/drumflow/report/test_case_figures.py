"""drumflow.report.case_figures: the per-case figures from a synthetic profile and its fit record."""

import json

from drumflow.campaign.synthetic import Truth, write_synthetic_campaign
from drumflow.report import case_figures
from drumflow_base.io import write_json
from model import fit_profile_file

PNG = b"\x89PNG\r\n\x1a\n"


def test_the_velocity_and_fields_figures_are_drawn(tmp_path):
    table = write_synthetic_campaign(tmp_path, [{"omega": 0.02, "H": 20.0}], Truth(), seed=5)
    csv = next(tmp_path.glob("case*/profiles.csv"))
    write_json(tmp_path / "fit.json", fit_profile_file(csv))
    assert json.loads((tmp_path / "fit.json").read_text())["status"] == "fitted"
    case_figures.plot_velocity_profile(csv, tmp_path / "fit.json", tmp_path / "v.png", case="c")
    case_figures.plot_fields(csv, tmp_path / "fit.json", tmp_path / "f.png", case="c")
    assert (tmp_path / "v.png").read_bytes()[:8] == PNG and (tmp_path / "f.png").read_bytes()[:8] == PNG
    assert table.is_file()
