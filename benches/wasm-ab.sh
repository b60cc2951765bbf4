#!/usr/bin/env bash
# wasm32 scalar A/B: `bench_report` built for wasm32-wasip1 (no simd128, so the one-lane
# backend) from revision REV and from this checkout's working tree, run alternately
# under Node, pinned to one core. Each run reports scalar ÷ naive glam per configuration
# (the median of per-round ratios, both engines in one process); this prints every
# run's ratio for each build, sorted, and their median.
#
# Usage, from anywhere:
#   benches/wasm-ab.sh [REV] [RUNS] [ROUNDS]        # defaults: HEAD 5 9
#   benches/wasm-ab.sh HEAD~1 5 9
# Needs node >= 20 and the wasm32-wasip1 target (`rustup target add wasm32-wasip1`).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
rev=${1:-HEAD} runs=${2:-5} rounds=${3:-9}
old=$root/target/wasm-ab-old
rm -rf "$old" && mkdir -p "$old"
git -C "$root" archive "$rev" | tar -x -C "$old"
# `tar` keeps the commit's mtimes; touch them so cargo never reuses a newer build.
find "$old" -type f -exec touch {} +
build() {
    cargo build --release --quiet --example bench_report --target wasm32-wasip1 \
        --manifest-path "$1/Cargo.toml" --target-dir "$2"
    cp "$2/wasm32-wasip1/release/examples/bench_report.wasm" "$3"
}
out=$root/target/wasm-ab
mkdir -p "$out"
build "$old" "$out/old-target" "$out/old.wasm"
build "$root" "$out/new-target" "$out/new.wasm"
echo "old: $(git -C "$root" rev-parse --short "$rev"); new: the working tree of $root"
printf 'configuration\tbuild\tscalar ÷ naive glam per run (sorted)\tmedian\n'
pin=()
command -v taskset >/dev/null && pin=(taskset -c 0)
for _ in $(seq "$runs"); do
    for b in old new; do
        # Columns of the report: configuration, engine, rate, range, × naive_glam, ...
        # Node has been seen to crash on exit after a full report has printed: what
        # printed is kept (a run that printed nothing adds no ratio).
        # (An inner shell reports the crash to its stderr, which goes nowhere.)
        bash -c '"$@"; exit 0' _ "${pin[@]}" node --no-warnings "$root/.ci/wasm-runner.mjs" \
            "$out/$b.wasm" --rounds "$rounds" 2>/dev/null |
            awk -F'|' -v b="$b" '$3 ~ /^ scalar $/ && $6 !~ /–/ {
                gsub(/^ +| +$/, "", $2); gsub(/ /, "", $6); print $2 "\t" b "\t" $6 }'
    done
done | sort -t$'\t' -k1,1 -k2,2r -k3,3n | awk -F'\t' '
    { key = $1 "\t" $2; v[key] = v[key] " " $3; n[key]++; order[key] = NR }
    END {
        for (k in v) {
            split(substr(v[k], 2), a, " ")
            m = n[k] % 2 ? a[(n[k] + 1) / 2] : (a[n[k] / 2] + a[n[k] / 2 + 1]) / 2
            print k "\t" substr(v[k], 2) "\t" m
        }
    }' | sort -t$'\t' -k1,1 -k2,2r
