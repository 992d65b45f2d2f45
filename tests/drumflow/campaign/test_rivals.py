"""drumflow.campaign.rivals: the comparison tables on synthetic stress profiles with a known truth, and on a committed one."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from drumflow.campaign.errors import CampaignError
from drumflow.campaign.rivals import (
    COMPARISON_COLUMNS,
    DETAIL_COLUMNS,
    TABERLET_COLUMNS,
    rank_campaign,
    rank_campaign_file,
)
from drumflow_base.profile_table import ProfileFormatError
from model.equations import velocity_profile
from model.rivals import MODELS, end_wall_friction_mu

REPO = Path(__file__).resolve().parents[3]
COMMITTED = REPO / "benchmarks" / "results" / "rivals"
THETA_DEG, GAP, WALL_SHARE, WALL_MU, COULOMB = 40.0, 2.33, 0.3, 0.2, 0.3


def write_stress_case(folder: Path, name: str, *, seed: int = 3, resolved_rows: int | None = None,
                      walls: bool = True) -> Path:
    """A profile CSV with stress columns whose velocity is Eq. 11 (gamma0 0.5, lambda 2.2, R 3), and its sidecar.

    The stress: mu of grains between walls of friction 0.3, a hydrostatic
    pressure, s_zz = P, the walls carrying 0.3 of the downhill weight with an
    effective friction 0.2 (their shear traction over their normal stress).
    `resolved_rows`: only the top rows have a resolved stress; `walls` False:
    no wall stress at all.
    """
    z = np.arange(-14.5, 0.0, 0.5)
    theta = math.radians(THETA_DEG)
    mu = end_wall_friction_mu(z, theta=theta, wall_friction=COULOMB, gap=GAP)
    pressure = 0.5 * math.cos(theta) * np.abs(z) + 0.02
    clean = velocity_profile(z, gamma0=0.5, lam=2.2, R=3.0)
    rng = np.random.default_rng(seed)
    err = np.sqrt((0.03 * clean) ** 2 + 1e-8)
    v = clean + err * rng.standard_normal(z.size)
    resolved = np.ones(z.size)
    if resolved_rows is not None:
        resolved[:-resolved_rows] = 0.0
    wall_pressure = pressure if walls else np.zeros(z.size)
    columns = {
        "z": z, "velocity": v, "velocity_err": err, "volume_fraction": np.full(z.size, 0.5),
        "volume_fraction_err": np.full(z.size, 0.01), "temperature": np.zeros(z.size), "n_samples": np.full(z.size, 100),
        "velocity_rel": v, "velocity_rel_err": err, "pressure": pressure, "shear_stress": mu * pressure,
        "normal_stress": pressure, "mu": mu, "mu_err": np.full(z.size, 0.01),
        "inertial_number": np.full(z.size, 0.01), "inertial_number_err": np.full(z.size, 0.001),
        "wall_share": np.full(z.size, WALL_SHARE if walls else 0.0), "wall_share_err": np.full(z.size, 0.02),
        "wall_shear_traction": -WALL_MU * wall_pressure, "wall_pressure": wall_pressure,
        "weight_downhill": 0.5 * math.sin(theta) * np.abs(z), "wall_load_downhill": np.zeros(z.size),
        "stress_resolved": resolved,
    }
    lines = [",".join(columns)] + [",".join(f"{columns[c][k]:.10g}" for c in columns) for k in range(z.size)]
    path = folder / f"{name}.csv"
    path.write_text("\n".join(lines) + "\n")
    sidecar = {"noise_floor": 1e-4, "theta_deg": THETA_DEG, "drum_thickness": GAP,
               "stress": {"coulomb_limit": {"pair": 0.4, "wall": COULOMB if walls else None}}}
    path.with_suffix(".json").write_text(json.dumps(sidecar))
    return path


def write_table(path: Path, rows: list[tuple[str, Path]]) -> Path:
    lines = ["case,profiles,omega,H"] + [f"{name},{profile},0.02,20" for name, profile in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def read_csv(path: Path) -> tuple[list[str], list[dict]]:
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        return list(reader.fieldnames), list(reader)


@pytest.fixture(scope="module")
def ranked(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rivals")
    cases = [("eq11", write_stress_case(folder, "eq11")),
             ("unresolved", write_stress_case(folder, "unresolved", resolved_rows=4)),
             ("no_walls", write_stress_case(folder, "no_walls", walls=False))]
    table = write_table(folder / "cases.csv", [(name, path.name) for name, path in cases])
    rankings = rank_campaign_file(table, folder / "out")
    return folder / "out", {r.case: r for r in rankings}


def test_comparison_csv_has_the_issues_columns_and_one_row_per_case_and_model(ranked):
    out, _ = ranked
    header, rows = read_csv(out / "comparison.csv")
    assert tuple(header) == COMPARISON_COLUMNS
    assert [(r["case"], r["model"]) for r in rows] == [(c, m) for c in ("eq11", "unresolved", "no_walls") for m in MODELS]
    assert [r["n_params"] for r in rows[:3]] == ["3", "3", "4"]
    header, detail = read_csv(out / "comparison_detail.csv")
    assert tuple(header) == DETAIL_COLUMNS and len(detail) == 9


def test_the_model_that_made_the_data_ranks_first(ranked):
    _, rows = read_csv(ranked[0] / "comparison.csv")
    eq11 = {r["model"]: r for r in rows if r["case"] == "eq11"}
    assert min(eq11, key=lambda m: float(eq11[m]["aic"])) == "bonamy_mills"
    assert min(eq11, key=lambda m: float(eq11[m]["bic"])) == "bonamy_mills"
    assert float(eq11["bonamy_mills"]["chi2_red"]) < 2.0
    assert float(eq11["local_mu_I"]["creep_residual"]) > 3.0  # Eq. 11 creeps, local mu(I) stops below mu_s


def test_a_case_that_cannot_be_compared_keeps_its_rows_empty_with_the_reason(ranked):
    out, rankings = ranked
    assert rankings["unresolved"].comparison is None and "rows" in rankings["unresolved"].reason
    _, rows = read_csv(out / "comparison.csv")
    failed = [r for r in rows if r["case"] == "unresolved"]
    assert [r["n_params"] for r in failed] == ["3", "3", "4"]
    assert all(r[k] == "" for r in failed for k in ("chi2_red", "aic", "bic", "creep_residual"))
    _, detail = read_csv(out / "comparison_detail.csv")
    assert {r["reason"] for r in detail if r["case"] == "unresolved"} == {rankings["unresolved"].reason}
    assert {r["reason"] for r in detail if r["case"] == "eq11"} == {""}


def test_the_narrow_channel_rows_are_the_hand_worked_values(ranked):
    out, rankings = ranked
    header, rows = read_csv(out / "taberlet.csv")
    assert tuple(header) == TABERLET_COLUMNS
    by_depth = {float(r["depth"]): r for r in rows if r["case"] == "eq11"}
    assert {2.0, 4.0, 6.0, 8.0} <= set(by_depth)
    tan_theta = math.tan(math.radians(THETA_DEG))
    row = by_depth[4.0]
    mu_grains = tan_theta - COULOMB * 4.0 / GAP  # s_zz = P, tau = mu P
    assert float(row["mu_grains"]) == pytest.approx(mu_grains, rel=1e-5)
    assert float(row["mu_wall_effective"]) == pytest.approx(WALL_MU, rel=1e-5)
    assert float(row["wall_term_taberlet_effective"]) == pytest.approx(WALL_MU * 4.0 / GAP, rel=1e-5)
    assert float(row["wall_term_taberlet_coulomb"]) == pytest.approx(COULOMB * 4.0 / GAP, rel=1e-5)
    assert float(row["wall_term_measured"]) == pytest.approx(tan_theta * WALL_SHARE, rel=1e-5)
    assert float(row["tan_theta_rebuilt"]) == pytest.approx(mu_grains + tan_theta * WALL_SHARE, rel=1e-5)
    R = rankings["eq11"].comparison["fits"]["bonamy_mills"].R
    base = [r for r in rows if r["case"] == "eq11" and r["layer_base"] == "True"]
    assert len(base) == 1 and abs(float(base[0]["depth"]) - R) < 0.3
    walls_off = [r for r in rows if r["case"] == "no_walls"]
    assert walls_off and all(r["mu_wall_effective"] == "" and r["wall_term_taberlet_coulomb"] == "" for r in walls_off)
    assert not [r for r in rows if r["case"] == "unresolved"]


def test_the_committed_benchmark_case_ranks_to_its_committed_numbers(tmp_path):
    case = "h20_omega0.01"
    table = write_table(tmp_path / "cases.csv", [(case, COMMITTED / "profiles" / f"{case}.csv")])
    rank_campaign_file(table, tmp_path)
    _, rows = read_csv(tmp_path / "comparison.csv")
    _, committed = read_csv(COMMITTED / "comparison.csv")
    assert rows == [r for r in committed if r["case"] == case]


def test_a_profile_without_stress_is_refused_and_nothing_is_written(tmp_path):
    plain = tmp_path / "plain.csv"
    plain.write_text("z,velocity_rel,velocity_rel_err\n-1,1,0.1\n")
    table = write_table(tmp_path / "cases.csv", [("plain", plain.name)])
    with pytest.raises(ProfileFormatError, match="missing column"):
        rank_campaign_file(table, tmp_path / "out")
    assert not (tmp_path / "out").exists()
    with pytest.raises(CampaignError, match="no cases"):
        rank_campaign([])
