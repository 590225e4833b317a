#!/bin/sh
# SPDX-License-Identifier: MIT
# Interleaved single-thread runs of `cratersim bench` for two or more binaries on the same cached bed:
# ROUNDS rounds, each running every binary once in turn, then the best and the median
# particle-steps/s per binary. On a shared machine whose speed drifts by tens of per cent from
# minute to minute, only alternating runs separate differences of a few per cent.
# Usage: bench/compare_binaries.sh GRAINS STEPS ROUNDS BINARY...   (env BENCH_BED_CACHE: the bed file,
#        default /tmp/cratersim-bench-bed-GRAINS.bin; the first run settles and caches it;
#        env BENCH_THREADS: the threads of every run, default 1;
#        env BENCH_CHECKPOINT: time STEPS steps from the state in that RUN.h5.checkpoint instead of
#        the bench bed (`cratersim bench --checkpoint`; GRAINS is then ignored), its bed from the
#        cache folder BENCH_CACHE_DIR; the figure is still particle-steps/s, live and held grains)
set -eu
[ $# -ge 4 ] || { echo "usage: $0 GRAINS STEPS ROUNDS BINARY..." >&2; exit 2; }
grains=$1 steps=$2 rounds=$3
shift 3
cache=${BENCH_BED_CACHE:-/tmp/cratersim-bench-bed-$grains.bin}
threads=${BENCH_THREADS:-1}
k=1
while [ "$k" -le "$rounds" ]; do
    for bin in "$@"; do
        if [ -n "${BENCH_CHECKPOINT:-}" ]; then
            v=$("$bin" -q bench --checkpoint "$BENCH_CHECKPOINT" ${BENCH_CACHE_DIR:+--cache-dir "$BENCH_CACHE_DIR"} \
                --steps "$steps" --threads-list "$threads" | awk -v key="threads_$threads" '$0 ~ key {print $2; exit}')
        else
            v=$("$bin" -q bench --grains "$grains" --steps "$steps" --threads-list "$threads" --bed-cache "$cache" |
                awk -v key="threads_$threads" '$0 ~ key {print $2; exit}')
        fi
        echo "$bin $v"
    done
    k=$((k + 1))
done | sort -k1,1 -k2,2g | awk '
    { v[$1] = v[$1] " " $2; n[$1]++ }
    END { for (b in v) { split(substr(v[b], 2), x, " "); printf "%s best %.4g median %.4g (%d runs)\n", b, x[n[b]], x[int((n[b] + 1) / 2)], n[b] } }'
