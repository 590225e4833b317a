#!/bin/sh
# SPDX-License-Identifier: MIT
# Cases side by side against threads per case: the same four-case sweep of the default scene (the
# first 50 ms of impact at alpha = 30, 45, 60, 90 deg on its 100 mm bed, ~16 000 grains) run with
# `--jobs 1 --threads C` and `--jobs C --threads 1` in turn, ROUNDS times, on a cached bed;
# prints the wall time of each run and the ratio per round. C = the cores of this machine.
# Usage: bench/sweep_jobs.sh BINARY [ROUNDS]   (docs/sweeps.md has the figures of 2026-12-19)
set -eu
[ $# -ge 1 ] || { echo "usage: $0 BINARY [ROUNDS]" >&2; exit 2; }
bin=$1 rounds=${2:-2}
cores=$(nproc)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/base.toml" <<'TOML'
include = ["scenes/default.toml"]
[run]
end_time_s = 0.05
[output]
path = "unused.h5"
TOML
cat > "$work/jobs.toml" <<'TOML'
scene = "base.toml"
[axes]
"impact.alpha_deg" = [30, 45, 60, 90]
TOML
"$bin" -q bed "$work/base.toml" > /dev/null  # the bed, cached before anything is timed
k=1
while [ "$k" -le "$rounds" ]; do
    for mode in "1 $cores" "$cores 1"; do
        set -- $mode
        rm -rf "$work/out"
        t0=$(date +%s.%N)
        "$bin" -q sweep "$work/jobs.toml" --out "$work/out" --jobs "$1" --threads "$2" > /dev/null
        t1=$(date +%s.%N)
        w=$(echo "$t1 - $t0" | bc)
        echo "round $k: --jobs $1 --threads $2: $w s"
        if [ "$1" = 1 ]; then one=$w; else echo "round $k: ratio $(echo "scale=2; $one / $w" | bc)x"; fi
    done
    k=$((k + 1))
done
