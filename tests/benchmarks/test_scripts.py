"""The benchmark scripts that stay run in make test: each in its --smoke or cheapest mode, from a fresh process."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(*args, cwd=ROOT):
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=600)


def test_paper_domain_sizes_the_campaign_within_its_budget():
    done = _run("benchmarks/paper_domain.py", "--size", "--rate", "1.8e6")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert any(line.startswith("paperdomain_h75_omega0.0187") and line.split()[-2] == "own" for line in lines)
    branched = [line for line in lines if line.startswith("paperdomain_h75b_")]
    assert len(branched) == 2 and all(line.split()[-2] == "branch" for line in branched), branched
    assert lines[-1].startswith("total: ") and "budget 4 core-hours" in lines[-1]


def test_paper_domain_refuses_a_bad_rate_in_one_line():
    done = _run("benchmarks/paper_domain.py", "--size", "--rate", "-1")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["paper_domain.py: --rate=-1.0: allowed: a finite number > 0"]


def test_paper_domain_collect_refuses_a_folder_without_results(tmp_path):
    done = _run("benchmarks/paper_domain.py", "--collect", str(tmp_path), "-o", str(tmp_path / "out"))
    assert done.returncode == 2 and "no results/ folder" in done.stderr
    assert not (tmp_path / "out").exists()


def test_dem_throughput_names_an_unknown_variant():
    done = _run("benchmarks/dem_throughput.py", "--variants", "skin 9 d")
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1
    assert done.stderr.startswith("error: dem_throughput.py: --variants: unknown skin 9 d (known: ")


@pytest.mark.dem
def test_dem_throughput_smoke_fills_the_smoke_drum_and_times_the_deck_and_one_variant(tmp_path):
    out = tmp_path / "throughput.csv"
    done = _run("benchmarks/dem_throughput.py", "--smoke", "-o", str(out))
    assert done.returncode == 0, done.stderr
    rows = _csv_rows(out)
    assert [(r["variant"], r["nprocs"]) for r in rows] == [("deck", "1"), ("skin 0.5 d, sort every 100 steps", "1")]
    assert rows[1]["skin_d"] == "0.5"
    assert all((r["atoms"], r["steps"]) == ("346", "400") and int(r["particle_steps_per_second"]) > 0 for r in rows)
    assert "the smoke drum: 346 grains, 400 rotating steps, 1 repeats; medians" in done.stdout


def test_verdict_rates_smoke_judges_one_campaign_of_each_truth_and_writes_nothing(tmp_path):
    out = tmp_path / "rates.csv"
    done = _run("benchmarks/verdict_rates.py", "--smoke", "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert "nothing written (--smoke)" in done.stdout and not out.exists()
    assert "paper_domain" in done.stdout and "Gaussian creep" in done.stdout


def _modulus_table(path, law):
    """A trade-off table whose reference and Young's-modulus rows follow `law` exactly, with 1% errors."""
    rows = ["knob,value,decay_length,decay_length_err,lam,lam_err"]
    for knob, modulus in (("reference", "reference"), ("youngs_modulus_pa", 5e5), ("youngs_modulus_pa", 5e7),
                          ("youngs_modulus_pa", 5e8)):
        E = 5e6 if modulus == "reference" else modulus
        rows.append(f"{knob},{modulus},{law(E)},{0.01 * law(E)},{2 * law(E)},{0.02 * law(E)}")
    path.write_text("\n".join(rows) + "\n")
    return path


def test_stiffness_law_recovers_a_known_power_law(tmp_path):
    import json

    table = _modulus_table(tmp_path / "tradeoff.csv", lambda E: 1.0 * (E / 5e6) ** 0.05)
    done = _run("benchmarks/stiffness_law.py", "--table", str(table), "-o", str(tmp_path / "law.json"))
    assert done.returncode == 0, done.stderr
    law = json.loads((tmp_path / "law.json").read_text())["decay_length"]["power_law"]
    expected = (2e11 / 5e6) ** 0.05
    assert abs(law["ratio_to_scene"] / expected - 1) < 1e-9
    assert law["ratio_ci95"][0] < expected < law["ratio_ci95"][1]
    assert law["chi2"] < 1e-12 and law["dof"] == 2


def test_stiffness_law_refuses_a_table_without_the_sweep_in_one_line(tmp_path):
    table = tmp_path / "tradeoff.csv"
    table.write_text("knob,value,decay_length,decay_length_err,lam,lam_err\nreference,reference,1,0.01,2,0.02\n")
    done = _run("benchmarks/stiffness_law.py", "--table", str(table), "-o", str(tmp_path / "law.json"))
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"stiffness_law: {table}: 1 measured Young's moduli for decay_length; at least 4 are needed"]
    assert not (tmp_path / "law.json").exists()


# kill_anywhere.py runs the smoke workflow seven times and kills it eight (a quarter of an hour): only its refusals
# of bad input are run here; the harness itself is drumflow.kill_anywhere, run by tests/workflow/test_kill_anywhere.py.
def test_kill_anywhere_refuses_to_delete_a_folder_it_did_not_fill_in_one_line(tmp_path):
    (tmp_path / "notes.txt").write_text("mine\n")
    output = tmp_path / "kill.json"
    done = _run("benchmarks/kill_anywhere.py", "--workdir", str(tmp_path), "--output", str(output))
    assert done.returncode == 2 and done.stdout == ""
    [line] = done.stderr.strip().splitlines()
    assert line.startswith(f"error: kill_anywhere.py: --workdir {tmp_path}: holds files but no config-seed1.yaml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_kill_anywhere_refuses_an_output_in_a_missing_folder_before_running(tmp_path):
    done = _run("benchmarks/kill_anywhere.py", "--workdir", str(tmp_path / "runs"),
                "--output", str(tmp_path / "missing" / "kill.json"))
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"error: kill_anywhere.py: --output {tmp_path / 'missing' / 'kill.json'}: no folder {tmp_path / 'missing'}"
        " (see --help)"]
    assert not (tmp_path / "runs").exists()


def _csv_rows(path):
    import csv

    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_model_coverage_in_two_trials_writes_a_row_per_configuration_and_parameter(tmp_path):
    out = tmp_path / "coverage.csv"
    done = _run("benchmarks/model_coverage.py", "--trials", "2", "-o", str(out))
    assert done.returncode == 0, done.stderr
    rows = _csv_rows(out)
    assert [(r["config"], r["parameter"]) for r in rows][:3] == [
        ("bed_asymptotic", "gamma0"), ("bed_asymptotic", "lam"), ("bed_asymptotic", "R")]
    assert len(rows) == 15 and len({r["config"] for r in rows}) == 5
    assert all(r["trials"] == "2" and int(r["fitted"]) + int(r["failures"]) == 2 for r in rows)
    assert all(0.0 <= float(r["coverage_2sigma"]) <= 1.0 for r in rows if r["fitted"] != "0")
    assert done.stdout.splitlines()[0].startswith("config,form,frame,errors,parameter,trials")


def test_paper_power_judges_one_synthetic_paper_campaign_claim_by_claim(tmp_path):
    from drumflow.campaign.verdicts import CLAIMS

    out = tmp_path / "power.csv"
    done = _run("benchmarks/paper_power.py", "--campaigns", "1", "-o", str(out))
    assert done.returncode == 0, done.stderr
    rows = _csv_rows(out)
    assert [r["claim_id"] for r in rows] == list(CLAIMS)
    for row in rows:  # one campaign: each claim has exactly one verdict
        shares = [float(row[v]) for v in ("holds", "fails", "inconclusive", "not tested")]
        assert row["campaigns"] == "1" and sorted(shares) == [0.0, 0.0, 0.0, 1.0], row
    assert "R_scaling" in done.stdout


def test_paper_power_refuses_no_campaigns_in_one_line(tmp_path):
    done = _run("benchmarks/paper_power.py", "--campaigns", "0", "-o", str(tmp_path / "power.csv"))
    assert done.returncode == 2 and done.stdout == "" and not (tmp_path / "power.csv").exists()
    assert done.stderr.strip().splitlines() == [
        "error: paper_power.py: --campaigns 0: allowed: an integer >= 1 (see --help)"]


def test_verdict_coverage_in_two_cases_counts_every_measure(tmp_path):
    out = tmp_path / "coverage.csv"
    done = _run("benchmarks/verdict_coverage.py", "--cases", "2", "-o", str(out))
    assert done.returncode == 0, done.stderr
    rows = _csv_rows(out)
    assert [r["measure"] for r in rows] == ["layer_curvature", "creep_curvature", "creep_stretch",
                                            "creep_length_ratio", "creep_over_layer_lambda", "layer_slope"]
    for row in rows:
        assert int(row["cases"]) <= 2 and float(row["covered_68"]) <= float(row["covered_95"]) <= 1.0, row
        assert float(row["median_half_width_95"]) > 0


def test_stopping_coverage_in_five_replicates_fills_its_grid(tmp_path):
    out = tmp_path / "stopping.csv"
    done = _run("benchmarks/stopping_coverage.py", "--replicates", "5", "-o", str(out))
    assert done.returncode == 0, done.stderr
    rows = _csv_rows(out)
    grid = {(float(r["tau"]), float(r["target_at"]), int(r["confirm"])) for r in rows}
    assert len(rows) == 18 and grid == {(t, a, c) for t in (1.0, 3.0, 6.0) for a in (0.25, 0.5, 0.75) for c in (1, 2)}
    assert all(r["replicates"] == "5" and 0.0 <= float(r["coverage_stopped"]) <= 1.0 for r in rows)


def test_seed_coverage_without_runs_measures_the_committed_trade_off_runs_between_seeds(tmp_path):
    import json

    out = tmp_path / "seed_coverage.json"
    done = _run("benchmarks/seed_coverage.py", "-o", str(out))
    assert done.returncode == 0, done.stderr
    between = json.loads(out.read_text())["between_seeds"]
    assert between["source"] == "benchmarks/results/tradeoff_runs.csv"
    assert len(between["per_setting"]) == between["settings"] >= 1
    assert between["runs"] >= 3 * between["settings"] and all(s["seeds"] >= 3 for s in between["per_setting"])
    assert 0.0 < between["coverage_68"] <= between["coverage_95"] <= 1.0 and between["rms_pull"] > 0
    assert f"between seeds: {between['runs']} runs of {between['settings']} settings" in done.stdout


def test_shared_fills_writes_the_demo_config_with_sharing_on_and_off_for_the_groups_asked(tmp_path):
    import yaml

    done = _run("benchmarks/shared_fills.py", "--write-configs", str(tmp_path / "configs"), "--groups", "h20,size")
    assert done.returncode == 0, done.stderr
    on, off = (yaml.safe_load((tmp_path / "configs" / f"{name}.yaml").read_text()) for name in ("on", "off"))
    assert on["dem"]["share_fills"] is True and off["dem"]["share_fills"] is False
    assert [g["label"] for g in on["campaign"]["groups"]] == ["h20", "size"] == [g["label"] for g in
                                                                               off["campaign"]["groups"]]
    assert {k: v for k, v in on.items() if k != "dem"} == {k: v for k, v in off.items() if k != "dem"}


def test_shared_fills_names_an_unknown_group_and_writes_nothing(tmp_path):
    done = _run("benchmarks/shared_fills.py", "--write-configs", str(tmp_path / "configs"), "--groups", "h20,h99")
    assert done.returncode != 0 and not (tmp_path / "configs").exists()
    assert done.stderr.strip().splitlines() == [
        "shared_fills.py: --groups: no group labelled h99 in config/config.yaml (it has h20, h20e, size)"]


# -- finished campaigns, as the workflow leaves them, holding only the files the benchmark scripts read ------------

STEPS = {"fill": 40000, "transient": 50000, "average": 40000, "total": 130000}
GRAINS = 346


def _case_files(root, case, *, seed=1, cpu_s=100.0, gamma0=0.6, theta_deg=30.0, steps_done=None, stop=None,
                scene_set=None):
    """One case's files under `root`/results: its scene.json, diagnostics.json, fit.json and benchmark rows."""
    import json

    from dem_cases.spec import builtin_scene, load_scene

    scene = load_scene(builtin_scene("smoke")).to_dict()
    scene["seed"] = seed
    for dotted, value in (scene_set or {}).items():
        *parents, last = dotted.split(".")
        node = scene
        for part in parents:
            node = node[part]
        node[last] = value
    record = {"scene": scene, "derived": {"steps": STEPS, "timestep_si": 2e-5, "particle_count": GRAINS}}
    diagnostics = {"steps_done": steps_done or STEPS["total"], "steps_total": STEPS["total"], "atoms": GRAINS,
                   "cpu_time_s": cpu_s, "wall_time_s": 1.25 * cpu_s, "liggghts_loop_time_s": 1.2 * cpu_s,
                   "nprocs": 1, "resumed_from": []}
    if stop is not None:
        diagnostics["average_stop"] = stop
    fit = {"status": "fitted", "steady": True, "steady_reason": "steady", "theta_deg": theta_deg,
           "theta_err_deg": 0.2, "noise_floor": 3e-4,
           "fit": {"gamma0": gamma0, "gamma0_err": 0.02, "lam": 2.0, "lam_err": 0.1,
                   "regimes": {"exponential": {"decay_length": 1.0, "decay_length_err": 0.05}}}}
    results = root / "results"
    files = {f"render_deck/{case}/scene.json": record, f"run_liggghts/{case}/scene.json": record,
             f"run_liggghts/{case}/diagnostics.json": diagnostics, f"fit_profile/{case}/fit.json": fit}
    for name, data in files.items():
        (results / name).parent.mkdir(parents=True, exist_ok=True)
        (results / name).write_text(json.dumps(data))
    for rule, wall in (("run_liggghts", 1.25 * cpu_s), ("coarse_grain_profiles", 2.0)):
        bench = results / "benchmarks" / rule / f"{case}.tsv"
        bench.parent.mkdir(parents=True, exist_ok=True)
        bench.write_text(f"s\tmax_rss\tcpu_time\n{wall}\t250.0\t{0.9 * cpu_s}\n")


def _judged_campaign(root, campaign, cases, verdicts):
    """The judge's cases.csv, verdicts.csv and campaign.json of `campaign` over `cases` ({claim: verdict})."""
    import json

    judged = root / "results" / "judge_campaign" / campaign
    judged.mkdir(parents=True, exist_ok=True)
    (judged / "cases.csv").write_text("case,profiles,omega,H\n" + "".join(f"{c},p.csv,0.03,10.0\n" for c in cases))
    (judged / "verdicts.csv").write_text("claim_id,verdict,measured\n"
                                         + "".join(f"{k},{v},0.5\n" for k, v in verdicts.items()))
    (judged / "campaign.json").write_text(json.dumps({
        "verdicts": [{"claim_id": k, "verdict": v} for k, v in verdicts.items()],
        "cases": [{"case": c} for c in cases], "form": "asymptotic", "wall_margin": 1.5}))


def test_advised_goal_sets_the_advised_campaign_against_the_given_one(tmp_path):
    import json

    given, advised = tmp_path / "decide", tmp_path / "advised"
    for root, campaign, costs in ((given, "decide", (100.0, 120.0)), (advised, "advised", (40.0, 50.0))):
        cases = [f"{campaign}_h20_seed{k}" for k in (1, 2)]
        for case, cpu in zip(cases, costs, strict=True):
            _case_files(root, case, cpu_s=cpu)
        verdicts = {"creep_exponential": "holds", "layer_linear": "fails" if root == given else "inconclusive"}
        _judged_campaign(root, campaign, cases, verdicts)
    out = tmp_path / "out"
    done = _run("benchmarks/advised_goal.py", str(given), str(advised), "--output-dir", str(out))
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "comparison.json").read_text())
    assert summary["given"] == {"core_seconds": 220.0, "runs": 2}
    assert summary["advised"] == {"core_seconds": 90.0, "runs": 2}
    assert abs(summary["cpu_ratio"] - 90.0 / 220.0) < 1e-12
    assert (summary["same_verdicts"], summary["claims"]) == (1, 2)
    assert [row["claim"] for row in _csv_rows(out / "comparison.csv")] == ["creep_exponential", "layer_linear"]
    assert "same verdict on 1 of 2 claims" in done.stdout


def test_advised_goal_names_the_folder_that_is_not_a_finished_campaign(tmp_path):
    done = _run("benchmarks/advised_goal.py", str(tmp_path), str(tmp_path), "--output-dir", str(tmp_path / "out"))
    assert done.returncode == 2 and not (tmp_path / "out").exists()
    assert done.stderr.strip().splitlines() == [
        f"error: advised_goal.py: not two finished campaigns: {tmp_path}: no results/judge_campaign/*/verdicts.csv:"
        " not a finished campaign's folder"]


def test_until_error_pairs_the_stopped_run_with_the_full_one_and_replays_its_checks(tmp_path):
    import json

    given, until = tmp_path / "given", tmp_path / "until"
    start = STEPS["fill"] + STEPS["transient"]
    checks = [{"step": start + 10000, "steady": True, "errors": {"gamma0": 0.08, "theta": 0.02}},
              {"step": start + 15000, "steady": True, "errors": {"gamma0": 0.045, "theta": 0.009}},
              {"step": start + 20000, "steady": True, "errors": {"gamma0": 0.04, "theta": 0.008}}]
    stop = {"stopped": True, "met": True, "check_cpu_time_s": 2.0, "checks": checks}
    _case_files(given, "demo_h20_omega0.02", cpu_s=100.0, gamma0=0.60)
    _case_files(until, "until_h20_omega0.02", cpu_s=60.0, gamma0=0.62, steps_done=start + 20000, stop=stop)
    _judged_campaign(given, "demo", ["demo_h20_omega0.02"], {"creep_exponential": "holds"})
    _judged_campaign(until, "until", ["until_h20_omega0.02"], {"creep_exponential": "holds"})
    out = tmp_path / "out"
    done = _run("benchmarks/until_error.py", str(given), str(until), "--output-dir", str(out))
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "until_error.json").read_text())
    assert (summary["cases"], summary["cases_stopped"], summary["same_verdicts"]) == (1, 1, True)
    assert abs(summary["cpu_ratio"] - 62.0 / 100.0) < 1e-12
    assert abs(summary["particle_steps_ratio"] - (start + 20000) / STEPS["total"]) < 1e-12
    replayed = {(r["targets"]["gamma0"], r["targets"]["theta"]): r["particle_steps"] for r in summary["replayed"]}
    assert len(replayed) == 8 and not any(g == 0.03 for g, _ in replayed)  # never met: the record cannot tell
    assert replayed[(0.1, 0.03)] == GRAINS * (start + 15000) and replayed[(0.05, 0.01)] == GRAINS * (start + 20000)
    [row] = _csv_rows(out / "until_error.csv")
    assert row["case"] == "h20_omega0.02" and float(row["gamma0_shift_in_err"]) == 1.0


def test_until_error_names_the_case_the_second_campaign_lacks(tmp_path):
    given, until = tmp_path / "given", tmp_path / "until"
    _case_files(given, "demo_h20", cpu_s=100.0)
    _judged_campaign(given, "demo", ["demo_h20"], {"creep_exponential": "holds"})
    _case_files(until, "until_h30", cpu_s=60.0)
    _judged_campaign(until, "until", ["until_h30"], {"creep_exponential": "holds"})
    done = _run("benchmarks/until_error.py", str(given), str(until), "--output-dir", str(tmp_path / "out"))
    assert done.returncode == 2 and not (tmp_path / "out").exists()
    assert done.stderr.strip().splitlines() == [
        f"error: until_error.py: not two finished campaigns: {until}: no case h20 (the cases of {given})"]


def test_paper_case_summarises_the_one_case_of_a_folder_against_the_goal(tmp_path):
    import json

    _case_files(tmp_path / "run", "paperuntil_h75_omega0.004", cpu_s=1800.0, gamma0=0.65, theta_deg=37.6)
    out = tmp_path / "out" / "paper_case.json"
    done = _run("benchmarks/paper_case.py", str(tmp_path / "run"), "benchmarks/paper_until_error.yaml", "-o", str(out))
    assert done.returncode == 0, done.stderr
    summary = json.loads(out.read_text())
    assert summary["case"] == "paperuntil_h75_omega0.004" and summary["config"] == "benchmarks/paper_until_error.yaml"
    assert (summary["core_hours"], summary["within_goal"], summary["gamma0"]) == (0.5, True, 0.65)
    assert summary["particle_steps"] == GRAINS * STEPS["total"] and summary["snakemake_benchmark_cpu_time"] == 1620.0
    # the smoke drum as run, and with config/paper.yaml's phases and time step: both estimated, the paper's dearer
    assert 0 < summary["estimate_core_hours_most"] < summary["as_given_estimate_core_hours"]
    assert done.stdout.startswith("paperuntil_h75_omega0.004: 0.500 core-hours (goal 1.5)")


def test_paper_case_refuses_a_folder_without_exactly_one_run(tmp_path):
    out = tmp_path / "paper_case.json"
    done = _run("benchmarks/paper_case.py", str(tmp_path), "x.yaml", "-o", str(out))
    assert done.returncode != 0 and not out.exists()
    assert done.stderr.strip().splitlines() == [
        f"paper_case.py: {tmp_path}: expected one finished run_liggghts case, found 0"]


def test_shared_fills_counts_a_shared_fill_once_and_pairs_the_cases_of_the_two_campaigns(tmp_path):
    import hashlib
    import json

    on, off = tmp_path / "share-on", tmp_path / "share-off"
    fill = on / "results" / "fill_drum" / "fill_h20"
    fill.mkdir(parents=True)
    (fill / "fill.json").write_text(json.dumps({
        "fill_key": "abc", "step": STEPS["fill"], "particle_count": GRAINS, "cpu_time_s": 30.0, "wall_time_s": 35.0,
        "nprocs": 1, "fill_fraction_settled": 0.5}))
    cases = ("demo_h20_omega0.02", "demo_h20_omega0.03", "demo_size_h30")
    for case, cpu in zip(cases, (60.0, 60.0, 100.0), strict=True):
        _case_files(on, case, cpu_s=cpu, gamma0=0.62)
        _case_files(off, case, cpu_s=100.0, gamma0=0.60)
    for case in cases[:2]:
        rundir = on / "results" / "run_liggghts" / case
        (rundir / "log.liggghts.1").write_text("the fill's log\n")
        digest = hashlib.sha256(b"the fill's log\n").hexdigest()
        (rundir / "fill_source.json").write_text(json.dumps({
            "fill_dir": "../../fill_drum/fill_h20", "log": "log.liggghts.1", "log_sha256": digest}))
    _judged_campaign(on, "demo", cases, {"creep_exponential": "holds", "layer_linear": "fails"})
    _judged_campaign(off, "demo", cases, {"creep_exponential": "holds", "layer_linear": "inconclusive"})
    out = tmp_path / "shared_fills.json"
    done = _run("benchmarks/shared_fills.py", str(on), str(off), "-o", str(out))
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    c = result["comparison"]
    assert (c["liggghts_cpu_time_s_shared"], c["liggghts_cpu_time_s_unshared"], c["cpu_saved_s"]) == (250.0, 300.0, 50.0)
    assert c["fills_saved"] == 1 and c["verdicts_differ"] == ["layer_linear"]
    assert c["particle_steps_shared"] == GRAINS * (2 * (STEPS["total"] - STEPS["fill"]) + STEPS["total"] + STEPS["fill"])
    [group] = c["groups"]
    assert group["cases"] == list(cases[:2]) and (group["cpu_time_s_shared"], group["cpu_time_s_unshared"]) == (150, 200)
    assert [r["branched_from"] for r in c["cases"]] == ["fill_h20", "fill_h20", None]
    assert all(abs(r["gamma0_pull"] - 0.02 / (0.02 * 2**0.5)) < 1e-9 for r in c["cases"])
    assert "ratio 0.833, 50 s saved" in done.stderr


def test_tradeoff_adds_a_campaign_to_the_committed_runs_scaled_by_its_repeated_reference_seed(tmp_path):
    import json

    added = tmp_path / "tradeoff-timestep"
    # The committed reference seed 1 cost 74.603 s (tradeoff_runs.csv): run twice as dear, the machine is twice as slow.
    _case_files(added, "tradeoff_reference_seed1", seed=1, cpu_s=2 * 74.603 - 2.0)
    for seed in (1, 2):
        _case_files(added, f"tradeoff_timestep_timestep_fraction0.1_seed{seed}", seed=seed, cpu_s=98.0,
                    gamma0=0.55 + 0.01 * seed, scene_set={"numerics.timestep_fraction": 0.1})
    out = tmp_path / "out"
    done = _run("benchmarks/tradeoff.py", str(added), "--from-runs", "benchmarks/results/tradeoff_runs.csv",
                "--output-dir", str(out))
    assert done.returncode == 0, done.stderr
    assert "added runs: CPU divided by 2.000" in done.stderr
    table = _csv_rows(out / "tradeoff.csv")
    [row] = [r for r in table if (r["knob"], r["value"]) == ("timestep_fraction", "0.1")]
    assert (row["n_seeds"], float(row["cpu_s"]), float(row["gamma0"])) == ("2", 50.0, 0.565)
    assert table[0]["knob"] == "reference" and table[-1]["basis"] == "extrapolated"  # real steel's cost
    runs = _csv_rows(out / "tradeoff_runs.csv")
    assert sum(r["case"].startswith("tradeoff_timestep_timestep_fraction0.1_") for r in runs) == 2
    assert len(runs) == len(_csv_rows(ROOT / "benchmarks" / "results" / "tradeoff_runs.csv")) + 2
    assert set(json.loads((out / "tradeoff_laws.json").read_text())) >= {"gamma0", "gamma0_claimed", "noise_floor"}
    assert (out / "tradeoff.png").stat().st_size > 0 and (out / "tradeoff_shifts.png").stat().st_size > 0


def test_rivals_ranks_a_committed_stress_profile_as_committed(tmp_path):
    committed = ROOT / "benchmarks" / "results" / "rivals"
    table = tmp_path / "campaign.csv"  # the committed campaign's first case, its profile where it is committed
    [first] = [row for row in _csv_rows(committed / "campaign.csv") if row["case"] == "h20_omega0.02"]
    table.write_text(f"case,profiles,omega,H\nh20_omega0.02,{committed / first['profiles']},0.02,20.0\n")
    done = _run("benchmarks/rivals.py", str(table), "-o", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    rows = _csv_rows(tmp_path / "out" / "comparison.csv")
    expected = [row for row in _csv_rows(committed / "comparison.csv") if row["case"] == "h20_omega0.02"]
    assert list(rows[0]) == ["case", "model", "n_params", "chi2_red", "aic", "bic", "creep_residual"]
    assert [(r["case"], r["model"]) for r in rows] == [(r["case"], r["model"]) for r in expected]
    for row, want in zip(rows, expected, strict=True):
        for key in ("chi2_red", "aic", "bic", "creep_residual"):
            assert abs(float(row[key]) - float(want[key])) <= 1e-4 * abs(float(want[key])), (row, want)
    assert {row["model"] for row in rows} == {"bonamy_mills", "local_mu_I", "nonlocal_fluidity"}
    for name in ("rivals_profiles.png", "mu_of_I.png", "wall_share.png", "comparison.html", "taberlet.csv"):
        assert (tmp_path / "out" / name).stat().st_size > 0, name
    assert len(done.stdout.splitlines()) == len(rows)


@pytest.fixture(scope="module")
def synthetic_run(tmp_path_factory):
    """A run folder of the synthetic drum (postproc.synthetic, theta = 40 deg): 40 frames, as text and binary dumps."""
    from postproc.synthetic import SyntheticDrum

    rundir = tmp_path_factory.mktemp("synthetic") / "case"
    drum = SyntheticDrum(drum_radius=10.0)
    drum.write_dumps(rundir, n_frames=40, seed=1, kind="text")
    drum.write_dumps(rundir, n_frames=40, seed=1, kind="binary")
    return rundir


def test_postproc_kernel_tradeoff_measures_every_kernel_on_a_synthetic_run(synthetic_run, tmp_path):
    out = tmp_path / "kernels.csv"
    done = _run("benchmarks/postproc_kernel_tradeoff.py", "--run", str(synthetic_run), "-o", str(out))
    assert done.returncode == 0, done.stderr
    rows = _csv_rows(out)
    assert [(r["kernel"], float(r["kernel_width"]), float(r["strip_half_width"])) for r in rows][:3] == [
        ("heaviside", 0.25, 3.0), ("heaviside", 0.5, 3.0), ("heaviside", 1.0, 3.0)]
    assert len(rows) == 9 and all(abs(float(r["theta_deg"]) - 40.0) < 1.0 for r in rows)
    layering = [float(r["nu_oscillation"]) for r in rows[:3]]
    assert layering == sorted(layering, reverse=True)  # a wider kernel smooths nu(z) more


def test_postproc_throughput_times_the_three_readers_on_a_synthetic_run(synthetic_run, tmp_path):
    import json

    done = _run("benchmarks/postproc_throughput.py", "--run", str(synthetic_run), "--repeat", "1",
                "--output-dir", str(tmp_path))
    assert done.returncode == 0, done.stderr
    rows = _csv_rows(tmp_path / "postproc_throughput.csv")
    assert [(r["reader"], r["dumps"]) for r in rows] == [("binary", "binary"), ("pandas", "text"),
                                                          ("mdanalysis", "text")]
    assert all(r["frames"] == "40" and float(r["read_atom_frames_per_s"]) > 0 for r in rows)
    assert len(json.loads((tmp_path / "postproc_throughput.json").read_text())["rows"]) == 3


@pytest.mark.dem
def test_stability_runs_a_finishing_and_a_failing_time_step_then_tabulates_them(tmp_path):
    workdir = tmp_path / "stability"
    done = _run("benchmarks/stability.py", "run", "--groups", "timestep", "--only", "E5e+06_dt0.7", "E5e+06_dt2",
                "--workdir", str(workdir))
    assert done.returncode == 0, done.stderr
    assert "2 cases," in done.stderr.splitlines()[-1]
    assert not any(workdir.rglob("dumps"))  # measured, then deleted
    table = _run("benchmarks/stability.py", "table", "--workdir", str(workdir), "-o", str(tmp_path / "s.csv"),
                 "--figure", str(tmp_path / "s.png"))
    assert table.returncode == 0, table.stderr
    finished, failed = _csv_rows(tmp_path / "s.csv")
    assert (finished["case"], finished["status"], finished["measured_regime"] != "") == ("E5e+06_dt0.7", "finished", True)
    assert finished["surface_central_rms"] != "" and finished["inside_schema"] == "False"
    assert (failed["case"], failed["status"], failed["failed_phase"]) == ("E5e+06_dt2", "failed", "fill")
    assert "Lost atoms" in failed["failure"] and (tmp_path / "s.png").stat().st_size > 0


def test_stability_names_a_case_that_is_not_in_its_groups(tmp_path):
    done = _run("benchmarks/stability.py", "run", "--groups", "timestep", "--only", "E5e+06_dt9",
                "--workdir", str(tmp_path / "stability"))
    assert done.returncode == 2 and not (tmp_path / "stability").exists()
    assert done.stderr.strip().splitlines() == [
        "error: stability.py: --only: no case E5e+06_dt9 in the groups timestep (see --help)"]


@pytest.mark.dem
def test_wall_geometry_smoke_runs_the_smooth_smoke_drum_between_mesh_end_walls_and_fits_it(tmp_path):
    import json

    done = _run("benchmarks/wall_geometry.py", "--smoke", "-o", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[-1]) == {"runs": 1, "folder": str(tmp_path)}
    rundir = tmp_path / "results" / "run_liggghts" / "wall_mesh_seed1"
    physics = (rundir / "physics.lmp").read_text()
    assert "mesh n_meshes 2 meshes end_lo end_hi" in physics and " primitive type 3 zplane" not in physics
    assert (rundir / "meshes" / "end_lo.stl").is_file()
    assert (tmp_path / "results" / "render_deck" / "wall_mesh_seed1" / "scene.json").is_file()
    fit = json.loads((rundir / "fit.json").read_text())
    # 0.4 s of averaging resolves too little of the smoke drum's creep to fit it: the record says so
    assert fit["status"] in ("fitted", "failed") and 20.0 < fit["theta_deg"] < 50.0 and fit["omega"] == 0.02


@pytest.mark.dem
def test_validate_ave_spatial_smoke_reads_the_dumps_as_liggghts_bins_them(tmp_path):
    import json

    out = tmp_path / "out"
    done = _run("benchmarks/validate_ave_spatial.py", "--smoke", "--workdir", str(tmp_path / "run"),
                "--output-dir", str(out))
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "postproc_ave_spatial.json").read_text())
    assert summary["command"].endswith("--smoke") and summary["particles"] > 100
    # 1. the dumps binned into ave/spatial's cells give its counts exactly and its velocities to dump precision
    reading = summary["reading"]
    assert reading["blocks"] >= 1 and reading["max_abs_count_difference"] < 1e-9
    assert reading["max_abs_vx_difference"] < 1e-4
    # 2, 3. the coarse-grainings compared row by row; 4. MDAnalysis on the text dumps is numpy on the binary ones
    assert set(summary["profiles_vs_ave_spatial"]) == {"mean", "frame"}
    assert summary["profiles_vs_ave_spatial"]["mean"]["rows_compared"] > 5
    same = summary["mdanalysis_text_vs_binary"]
    assert same["window_equal"] and same["max_abs_velocity_difference"] < 1e-4
    tables = _csv_rows(out / "postproc_ave_spatial.csv")
    assert {r["surface_reference"] for r in tables} == {"mean", "frame"}
    assert (out / "postproc_default_profile.csv").stat().st_size > 0
    assert (tmp_path / "run" / "case" / "ave_spatial.txt").is_file()


@pytest.fixture(scope="module")
def rivals_smoke(tmp_path_factory):
    """benchmarks/rivals_runs.py --smoke's folder: runs/ (the smoke drum with and without contacts) and results/."""
    folder = tmp_path_factory.mktemp("rivals-smoke")
    done = _run("benchmarks/rivals_runs.py", "--smoke", "--output-dir", str(folder))
    return folder, done


@pytest.mark.dem
def test_rivals_runs_smoke_runs_with_and_without_contacts_and_checks_the_stress_against_liggghts(rivals_smoke):
    import json

    folder, done = rivals_smoke
    assert done.returncode == 0, done.stderr
    results = folder / "results"
    with_contacts, without = _csv_rows(results / "contact_cost.csv")
    assert (with_contacts["contacts"], without["contacts"]) == ("True", "False")
    assert int(with_contacts["pair_frames"]) > 0 and without["pair_frames"] == "0"
    assert with_contacts["steps"] == without["steps"]
    assert _csv_rows(results / "campaign.csv") == [
        {"case": "h6_omega0.02", "profiles": "profiles/h6_omega0.02.csv", "omega": "0.02", "H": "6.0"}]
    summary = json.loads((results / "runs_summary.json").read_text())["h6_omega0.02"]
    # the contact lists' whole-drum stress is LIGGGHTS' own compute stress/atom, frame by frame
    assert summary["stress_atom"]["frames"] > 5 and summary["stress_atom"]["trace_max_abs"] < 1e-3
    assert 0.0 < summary["wall_share"]["z=-1"]["wall_share"] < 1.0
    assert _csv_rows(results / "stress_atom_check.csv")[0]["case"] == "h6_omega0.02"
    assert "stress" in json.loads((results / "profiles" / "h6_omega0.02.json").read_text())


@pytest.mark.dem
def test_paper_domain_coarse_coarse_grains_a_run_with_contacts_three_ways_and_its_stress(rivals_smoke, tmp_path):
    import json

    folder, made = rivals_smoke
    assert made.returncode == 0, made.stderr
    done = _run("benchmarks/paper_domain_coarse.py", str(folder / "runs" / "h6_omega0.02"), str(tmp_path))
    assert done.returncode == 0, done.stderr
    for name in ("profiles", "gaussian_kernel", "mean_surface", "stress"):
        assert _csv_rows(tmp_path / f"{name}.csv"), name
    settings = {name: json.loads((tmp_path / f"{name}.json").read_text())["settings"]
                for name in ("profiles", "gaussian_kernel", "mean_surface")}
    assert settings["profiles"]["strip_half_width"] == 5.0 and settings["gaussian_kernel"]["kernel"] == "gaussian"
    assert settings["mean_surface"]["surface_reference"] == "mean"
    assert "pressure" in _csv_rows(tmp_path / "stress.csv")[0]
    assert [line.split()[0] for line in done.stderr.splitlines()] == ["profiles", "gaussian_kernel", "mean_surface",
                                                                     "stress"]
