"""drumflow.campaign.cost: CPU seconds per job from Snakemake's benchmark files."""

from drumflow.campaign.cost import cost_table


def test_cost_table_reads_snakemake_benchmarks(tmp_path):
    header = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    paths = {}
    for case, seconds in (("a", 10.0), ("b", 20.0)):
        path = tmp_path / f"{case}.tsv"
        path.write_text(header + f"{seconds}\t0:00:10\t100.5\t200\t90\t95\t0\t1\t180\t{2 * seconds}\n")
        paths[case] = path
    table = cost_table({"run_liggghts": paths})
    assert table["cpu_s"].tolist() == [20.0, 40.0]
    assert table["wall_s"].sum() == 30.0
