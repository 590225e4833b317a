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
#        bench/run_liggghts_comparison.sh --impact [SCENE] [STEPS]
#   --impact: an impact instead of the bed at rest (`cratersim bench --impact`, bench/impact.in):
#   SCENE (default datasets/scenes/bench/impact_120x55.toml) on its bed from the bed cache, the
#   bodies exported with their velocities, STEPS (default 5000) timed after one trajectory interval.
#   env CRATERSIM: the binary; REPEATS (default 3); BENCH_WORK, BENCH_BED_CACHE: work folder, bed
#   cache (a file; with --impact, the bed cache folder)
# With --impact the JSON also gives both codes' projectile speed at the end and along the run
# (`projectile_speed_series`: ours every 50 steps of run 1; `liggghts_projectile_speed_series`:
# every 500, per rank count): they agree to 1e-4 for about 1700 steps and part after it, by chaos
# and because LIGGGHTS's own result moves with its neighbour skin (sim/README.md, "Thread scaling":
# "Why the two differ").
set -eu
here=$(cd "$(dirname "$0")" && pwd)
bin=${CRATERSIM:-$here/../build/release/app/cratersim}
impact=0
if [ "${1:-}" = "--impact" ]; then
    impact=1
    shift
fi
if [ "$impact" = 1 ]; then
    scene=${1:-$here/../datasets/scenes/bench/impact_120x55.toml}
    steps=${2:-5000}
else
    grains=${1:-100000}
    steps=${2:-500}
fi
repeats=${REPEATS:-3}
work=${BENCH_WORK:-$(mktemp -d)}
if [ "$impact" = 1 ]; then
    cache=${BENCH_BED_CACHE:-$work/beds}
    mkdir -p "$cache"
else
    cache=${BENCH_BED_CACHE:-$work/bed-$grains.bin}
fi
have_liggghts=1
command -v liggghts > /dev/null 2>&1 || have_liggghts=0
[ "$have_liggghts" = 1 ] || echo "run_liggghts_comparison: liggghts not installed; cratersim figures only" >&2

r=1
while [ "$r" -le "$repeats" ]; do
    if [ "$impact" = 1 ]; then
        "$bin" -q bench --json --impact "$scene" --steps "$steps" --threads-list 1,2 \
            --cache-dir "$cache" --write-liggghts-data "$work" > "$work/ours.$r.json"
        deck=impact.in data=impact.data vars=impact.vars
    else
        "$bin" -q bench --json --grains "$grains" --steps "$steps" --threads-list 1,2 \
            --bed-cache "$cache" --write-liggghts-data "$work" > "$work/ours.$r.json"
        deck=bench.in data=bed.data vars=bench.vars
    fi
    if [ "$have_liggghts" = 1 ]; then
        for np in 1 2; do
            (cd "$work" && mpirun --allow-run-as-root --bind-to core -np "$np" liggghts -echo none -screen none \
                -log "$work/liggghts.$np.$r.log" -in "$here/$deck" \
                -var datafile "$work/$data" -var vars "$work/$vars" -var steps "$steps") > /dev/null
        done
    fi
    r=$((r + 1))
done
python3 - "$work" "$repeats" "$have_liggghts" "$impact" <<'PY'
import json, re, statistics, sys
work, repeats, have, impact = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1", sys.argv[4] == "1"
runs = [json.load(open(f"{work}/ours.{r}.json")) for r in range(1, repeats + 1)]
ours = json.load(open(f"{work}/ours.1.json"))  # a copy: the medians below must not overwrite run 1
keys = list(ours["particle_steps_per_s"].keys())
ours["particle_steps_per_s"] = {k: statistics.median(run["particle_steps_per_s"][k] for run in runs) for k in keys}
ours["particle_steps_per_s_runs"] = {k: [run["particle_steps_per_s"][k] for run in runs] for k in keys}
ours["repeats"] = repeats
if have:
    theirs = {1: [], 2: []}
    speed, series = {}, {}
    for r in range(1, repeats + 1):
        for np in (1, 2):
            text = open(f"{work}/liggghts.{np}.{r}.log").read()
            # Last run: "Loop time of T on P procs for N steps with M atoms"
            t, p, n, m = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)[-1]
            theirs[np].append(int(m) * int(n) / float(t))
            if impact:  # the projectile's speed at the end (impact.in's thermo: step atoms v_vp cpu)
                rows = re.findall(r"^\s*(\d+)\s+(\d+)\s+([0-9.eE+-]+)\s+[0-9.eE+-]+\s*$", text, re.M)
                speed[f"ranks_{np}"] = float(rows[-1][2])
                if r == 1:  # and along the run, a row per step printed (a run's first row repeats the last)
                    by_step = {int(row[0]): float(row[2]) for row in rows}
                    series[f"ranks_{np}"] = {"steps": sorted(by_step), "speed_m_s": [by_step[k] for k in sorted(by_step)]}
    if impact:
        ours["liggghts_projectile_speed_end_m_s"] = speed
        ours["liggghts_projectile_speed_series"] = series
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
