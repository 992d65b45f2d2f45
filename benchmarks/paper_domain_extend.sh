#!/bin/bash
# Continue a finished case of config/paper_domain.yaml with 4.8 s of averaging instead of 3 s, from its
# newest restart, outside the workflow (measured 2026-12-21: the H = 75 d case at Omega = 0.016 and the
# second seed at 0.014 had no drift left after 3 s but windows of 54-55 frames, fewer than the 73 that 4
# blocks of 3 correlation times need). Then coarse-grain it as the workflow does:
#   benchmarks/paper_domain_extend.sh WORKDIR CASE OUT
#   .venv/bin/python benchmarks/paper_domain_coarse.py OUT/CASE OUT/CASE.profiles
# The run's own steps continue the committed run; its cpu_time_s counts the extension only.
set -euo pipefail
WORKDIR=$1 CASE=$2 OUT=$3
SRC=$WORKDIR/results/run_liggghts/$CASE
DST=$OUT/$CASE
[ -f "$SRC/diagnostics.json" ] || { echo "paper_domain_extend.sh: $SRC: not a finished run" >&2; exit 2; }
mkdir -p "$OUT"; rm -rf "$DST"; cp -a "$SRC" "$DST"; rm -f "$DST/diagnostics.json" "$DST/run.lock"
.venv/bin/python - "$DST" <<'PY'
import json, sys, yaml
d = json.load(open(f"{sys.argv[1]}/scene.json"))["scene"]
if d["friction"].get("rolling") is None:
    d["friction"].pop("rolling", None)
d["numerics"]["dump_interval"] = {"seconds": d["numerics"]["dump_interval"]["seconds"]}
d["phases"] = {"fill": {"seconds": d["phases"]["fill"]["seconds"]},
               "transient": {"revolutions": d["phases"]["transient"]["revolutions"]},
               "average": {"until_error": d["phases"]["average"]["until_error"], "max": {"seconds": 4.8}}}
yaml.safe_dump(d, open(f"{sys.argv[1]}.yaml", "w"))
PY
.venv/bin/python -m dem_cases render "$DST.yaml" -o "$DST.render" --dump-format binary
for f in in.drum in.resume physics.lmp rotate.lmp scene.json; do cp "$DST.render/$f" "$DST/$f"; done
.venv/bin/python -m dem_cases run "$DST" --np 1
