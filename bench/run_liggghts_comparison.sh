#!/bin/sh
# SPDX-License-Identifier: MIT
# Runs `cratersim bench` and LIGGGHTS 3.8 (Debian package `liggghts`) on the same settled bed with
# the same contact model, back to back, and prints cratersim's JSON with the LIGGGHTS figures and
# `liggghts_ratio` (ours over theirs, per core: 1 thread against 1 MPI rank) added.
# The pair (ours, theirs) is run REPEATS times, alternating, because a shared machine's speed drifts
# by tens of per cent from minute to minute: each run's ratio is taken between the two codes run back
# to back, and the JSON gives the median of those ratios (`liggghts_ratio`), each run's ratio
# (`liggghts_ratio_runs`), and the median throughput of each code.
# Usage: bench/run_liggghts_comparison.sh [GRAINS] [STEPS]
#   env CRATERSIM: the binary; REPEATS (default 3); BENCH_WORK, BENCH_BED_CACHE: work folder, bed cache
set -eu
here=$(cd "$(dirname "$0")" && pwd)
bin=${CRATERSIM:-$here/../build/release/app/cratersim}
grains=${1:-100000}
steps=${2:-500}
repeats=${REPEATS:-3}
work=${BENCH_WORK:-$(mktemp -d)}
cache=${BENCH_BED_CACHE:-$work/bed-$grains.bin}
have_liggghts=1
command -v liggghts > /dev/null 2>&1 || have_liggghts=0
[ "$have_liggghts" = 1 ] || echo "run_liggghts_comparison: liggghts not installed; cratersim figures only" >&2

r=1
while [ "$r" -le "$repeats" ]; do
    "$bin" -q bench --json --grains "$grains" --steps "$steps" --threads-list 1,2 \
        --bed-cache "$cache" --write-liggghts-data "$work" > "$work/ours.$r.json"
    if [ "$have_liggghts" = 1 ]; then
        for np in 1 2; do
            (cd "$work" && mpirun --allow-run-as-root --bind-to core -np "$np" liggghts -echo none -screen none \
                -log "$work/liggghts.$np.$r.log" -in "$here/bench.in" \
                -var datafile "$work/bed.data" -var vars "$work/bench.vars" -var steps "$steps") > /dev/null
        done
    fi
    r=$((r + 1))
done
python3 - "$work" "$repeats" "$have_liggghts" <<'PY'
import json, re, statistics, sys
work, repeats, have = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
runs = [json.load(open(f"{work}/ours.{r}.json")) for r in range(1, repeats + 1)]
ours = runs[0]
keys = list(ours["particle_steps_per_s"].keys())
ours["particle_steps_per_s"] = {k: statistics.median(run["particle_steps_per_s"][k] for run in runs) for k in keys}
ours["particle_steps_per_s_runs"] = {k: [run["particle_steps_per_s"][k] for run in runs] for k in keys}
ours["repeats"] = repeats
if have:
    theirs = {1: [], 2: []}
    for r in range(1, repeats + 1):
        for np in (1, 2):
            text = open(f"{work}/liggghts.{np}.{r}.log").read()
            # Last run: "Loop time of T on P procs for N steps with M atoms"
            t, p, n, m = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)[-1]
            theirs[np].append(int(m) * int(n) / float(t))
    ours["liggghts_particle_steps_per_s"] = {f"ranks_{np}": statistics.median(v) for np, v in theirs.items()}
    ours["liggghts_particle_steps_per_s_runs"] = {f"ranks_{np}": v for np, v in theirs.items()}
    ratio1 = [run["particle_steps_per_s"]["threads_1"] / theirs[1][i] for i, run in enumerate(runs)]
    ratio2 = [run["particle_steps_per_s"]["threads_2"] / theirs[2][i] for i, run in enumerate(runs)]
    ours["liggghts_ratio"] = statistics.median(ratio1)
    ours["liggghts_ratio_runs"] = ratio1
    ours["liggghts_ratio_2_cores"] = statistics.median(ratio2)
    ours["liggghts_ratio_2_cores_runs"] = ratio2
ours["liggghts_work_dir"] = work
print(json.dumps(ours, indent=2))
PY
