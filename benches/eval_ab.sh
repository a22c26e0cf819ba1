#!/usr/bin/env bash
# Whole-process `eval` of one case table by several builds, alternating (build after build, then
# the next round), on 1 and 2 threads: on a VM whose speed drifts from minute to minute the builds
# then see the same drift. Prints the minimum, the median and every wall time per build and
# thread count, and the best of AVX-512 and AVX2 the CPU has (the kernel's ISA, as `eval` prints it without `--quiet`).
#
#   bash benches/eval_ab.sh ROUNDS CASES.csv BIN...     (from the repository's root)
#   EVAL_ARGS='--set solver.t_end_s=1e-4' bash benches/eval_ab.sh ...   (extra `eval` arguments)
# e.g. bash benches/eval_ab.sh 3 cases.csv /tmp/old/railimpact target/release/railimpact
# The case table is the gondola study's own design (results/bench/end_to_end.md says how it was made).
set -euo pipefail
rounds=$1 cases=$2
shift 2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
if grep -qw avx512f /proc/cpuinfo; then echo "cpu has: avx512f"; elif grep -qw avx2 /proc/cpuinfo; then echo "cpu has: avx2"; else echo "cpu has: neither avx2 nor avx512f"; fi
for _ in $(seq "$rounds"); do
    for b in "$@"; do
        for t in 1 2; do
            s=$(date +%s.%N)
            # shellcheck disable=SC2086  # EVAL_ARGS is a list of words
            "$b" eval studies/gondola_double_stack_mc.toml --cases "$cases" --out "$out/o.parquet" --threads "$t" --quiet ${EVAL_ARGS-}
            e=$(date +%s.%N)
            echo "$b $t $(echo "$e - $s" | bc)"
        done
    done
done | python3 -c '
import statistics, sys
d = {}
for line in sys.stdin:
    b, t, x = line.split()
    d.setdefault((b, t), []).append(float(x))
for (b, t), v in d.items():
    print(f"{b} {t} thread(s): min {min(v):.3f} s, median {statistics.median(v):.3f} s; all " + " ".join(f"{x:.2f}" for x in v))
'
