#!/bin/sh
# SPDX-License-Identifier: MIT
# Runs `cratersim bench` and LIGGGHTS 3.8 (Debian package `liggghts`) on the same settled bed with
# the same contact model, back to back, and prints cratersim's JSON with the LIGGGHTS figures and
# `liggghts_ratio` (ours over theirs, per core: 1 thread against 1 MPI rank) added.
# Usage: bench/run_liggghts_comparison.sh [GRAINS] [STEPS]   (env CRATERSIM: the binary)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
bin=${CRATERSIM:-$here/../build/release/app/cratersim}
grains=${1:-100000}
steps=${2:-500}
work=${BENCH_WORK:-$(mktemp -d)}
cache=${BENCH_BED_CACHE:-$work/bed-$grains.bin}

"$bin" -q bench --json --grains "$grains" --steps "$steps" --threads-list 1,2 \
    --bed-cache "$cache" --write-liggghts-data "$work" > "$work/ours.json"

if ! command -v liggghts > /dev/null 2>&1; then
    echo "run_liggghts_comparison: liggghts not installed; cratersim figures only" >&2
    cat "$work/ours.json"
    exit 0
fi
for np in 1 2; do
    (cd "$work" && mpirun --allow-run-as-root --bind-to core -np "$np" liggghts -echo none -screen none \
        -log "$work/liggghts.$np.log" -in "$here/bench.in" \
        -var datafile "$work/bed.data" -var vars "$work/bench.vars" -var steps "$steps") > /dev/null
done
python3 - "$work" <<'PY'
import json, re, sys
work = sys.argv[1]
ours = json.load(open(f"{work}/ours.json"))
theirs = {}
for np in (1, 2):
    text = open(f"{work}/liggghts.{np}.log").read()
    # Last run: "Loop time of T on P procs for N steps with M atoms"
    t, p, n, m = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)[-1]
    theirs[f"ranks_{np}"] = int(m) * int(n) / float(t)
ours["liggghts_particle_steps_per_s"] = theirs
ours["liggghts_ratio"] = ours["particle_steps_per_s"]["threads_1"] / theirs["ranks_1"]
ours["liggghts_ratio_2_cores"] = ours["particle_steps_per_s"]["threads_2"] / theirs["ranks_2"]
ours["liggghts_work_dir"] = work
print(json.dumps(ours, indent=2))
PY
