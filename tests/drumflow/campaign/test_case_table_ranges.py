"""python -m drumflow judge refuses, in one line and before any fit, a number outside its physical range.

Each bad value of a case table (or of a sidecar the judge reads) is one line
naming the file, the line and the column (or the key) and the allowed range,
exit 2, and nothing written.
"""

import json
import re
import shutil
import subprocess
import sys

import pytest

from drumflow.__main__ import main
from drumflow.campaign.judge import RANGES, read_case_table
from drumflow.campaign.synthetic import Truth, write_synthetic_campaign

HEADER = "case,profiles,omega,H,restitution,theta_deg,theta_err_deg,noise_floor,cpu_s,average_fraction\n"
GOOD = {"omega": "0.02", "H": "20", "restitution": "0.6", "theta_deg": "38", "theta_err_deg": "0.2",
        "noise_floor": "2e-4", "cpu_s": "812.5", "average_fraction": "0.5"}


def table_with(tmp_path, **bad) -> str:
    values = {**GOOD, **bad}
    path = tmp_path / "cases.csv"
    path.write_text(HEADER + "a,a.csv," + ",".join(values[c] for c in GOOD) + "\n")
    return str(path)


def judged(tmp_path, table, capsys):
    out = tmp_path / "out"
    status = main(["judge", str(table), "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    return status, err, out


@pytest.mark.parametrize(("column", "text", "allowed"), [
    # sqrt(1.4 / 1) = 1.1832: no drum of H > 1 d turns that fast without centrifuging
    ("omega", "1e308", "0 < omega < 1.18322 (the drum must turn and must not centrifuge: Omega^2 H below 1.4"),
    ("omega", "0", "0 < omega < 1.18322"),
    ("omega", "-0.02", "0 < omega < 1.18322"),
    ("H", "inf", "1 < H <= 100000 (a drum radius in grain diameters"),
    ("H", "1", "1 < H <= 100000"),
    ("H", "1e6", "1 < H <= 100000"),
    ("restitution", "2", "0 < restitution <= 1 (a coefficient of restitution)"),
    ("restitution", "0", "0 < restitution <= 1"),
    ("theta_deg", "90", "0 < theta_deg < 90 (a flow angle"),
    ("theta_deg", "-1e308", "0 < theta_deg < 90"),
    ("theta_err_deg", "1e308", "0 <= theta_err_deg < 90"),
    ("noise_floor", "nan", "0 <= noise_floor < 1 (a velocity noise floor"),
    ("noise_floor", "-1e-4", "0 <= noise_floor < 1"),
    ("cpu_s", "1e308", "0 <= cpu_s < 1e+12 (CPU seconds of one run"),
    ("cpu_s", "-1", "0 <= cpu_s < 1e+12"),
    ("average_fraction", "1.5", "0 <= average_fraction <= 1 (a share of the run's steps)"),
])
def test_a_number_out_of_its_range_is_one_line_naming_file_line_column_and_range(tmp_path, capsys, column, text,
                                                                                 allowed):
    table = table_with(tmp_path, **{column: text})
    status, err, out = judged(tmp_path, table, capsys)
    assert status == 2
    assert len(err) == 1, err
    assert err[0].startswith(f"error: {table} line 2: column {column!r} has {text!r}; allowed: {allowed}"), err[0]
    assert not out.exists()


def test_every_number_the_judge_reads_has_a_range():
    assert set(RANGES) == {"omega", "H", "restitution", "theta_deg", "theta_err_deg", "noise_floor", "cpu_s",
                           "average_fraction", "particle_steps"}


def test_the_edges_of_each_range_that_are_allowed_are_read(tmp_path):
    table = table_with(tmp_path, H="100000", omega="0.0037", restitution="1", theta_err_deg="0", noise_floor="0",
                       cpu_s="0", average_fraction="1")
    [case] = read_case_table(table)
    assert (case["H"], case["restitution"], case["average_fraction"]) == (1e5, 1.0, 1.0)


def test_a_centrifuging_drum_is_refused_with_the_bound_at_its_H(tmp_path, capsys):
    # H = 20 d: Omega < sqrt(1.4 / 20) = 0.26458; Omega = 0.3 gives Omega^2 H = 1.8
    table = table_with(tmp_path, omega="0.3")
    status, err, out = judged(tmp_path, table, capsys)
    assert status == 2 and len(err) == 1
    assert f"{table} line 2: column 'omega' has 0.3; allowed: 0 < omega < sqrt(1.4 / H) = 0.2646 at H = 20 d" in err[0]
    assert "Omega^2 H = 1.8: the drum centrifuges" in err[0]
    assert not out.exists()


def test_a_cataracting_drum_is_still_read(tmp_path):
    # Omega^2 H = 0.25^2 * 20 = 1.25 < 1.4: the judge's rolling precondition says why it is left out
    [case] = read_case_table(table_with(tmp_path, omega="0.25"))
    assert case["omega"] == 0.25


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ranges")
    return write_synthetic_campaign(folder, [{"omega": w, "H": 20.0} for w in (0.01, 0.02)], Truth(), seed=5)


@pytest.mark.parametrize(("key", "value", "allowed"), [
    ("theta_deg", 1e308, "0 < theta_deg < 90"),      # was numpy's LinAlgError in the flow-angle fit, exit 1
    ("theta_deg", -1e308, "0 < theta_deg < 90"),
    ("theta_err_deg", 1e308, "0 <= theta_err_deg < 90"),
    ("noise_floor", 1e308, "0 <= noise_floor < 1"),  # was an overflow warning and a fit on no rows
])
def test_a_sidecar_number_out_of_range_is_one_line_naming_the_sidecar_and_key(campaign, tmp_path, capsys, key, value,
                                                                              allowed):
    folder = tmp_path / "campaign"
    shutil.copytree(campaign.parent, folder)
    [first, _] = read_case_table(folder / "cases.csv")
    sidecar = folder / first["case"] / "profiles.json"
    data = json.loads(sidecar.read_text())
    data[key] = value
    sidecar.write_text(json.dumps(data))
    status, err, out = judged(tmp_path, folder / "cases.csv", capsys)
    assert status == 2 and len(err) == 1, err
    assert err[0].startswith(f"error: {sidecar}: key {key!r} has {value!r} (the sidecar of the case on"
                             f" {folder / 'cases.csv'} line 2); allowed: {allowed}"), err[0]
    assert not out.exists()


def test_a_sidecar_number_the_case_table_overrides_is_not_read(campaign, tmp_path):
    folder = tmp_path / "campaign"
    shutil.copytree(campaign.parent, folder)
    sidecar = folder / read_case_table(folder / "cases.csv")[0]["case"] / "profiles.json"
    sidecar.write_text(json.dumps({**json.loads(sidecar.read_text()), "theta_deg": 1e308}))
    text = (folder / "cases.csv").read_text().splitlines()
    table = folder / "given.csv"
    table.write_text("\n".join([text[0] + ",theta_deg"] + [line + ",38" for line in text[1:]]) + "\n")
    assert [case["theta_deg"] for case in read_case_table(table)] == [38.0, 38.0]


def test_python_dash_m_drumflow_judge_on_omega_1e308_exits_2_without_a_traceback(tmp_path):
    table = table_with(tmp_path, omega="1e308")
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "drumflow", "judge", table, "-o", str(out)],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 2, result.stderr
    assert result.stdout == ""
    [line] = result.stderr.strip().splitlines()
    assert re.fullmatch(r"error: .*cases\.csv line 2: column 'omega' has '1e308'; allowed: 0 < omega < 1\.18322 .*",
                        line), line
    assert "Traceback" not in result.stderr and "OverflowError" not in result.stderr
    assert not out.exists()
