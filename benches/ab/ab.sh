#!/usr/bin/env bash
# Same-process A/B of this checkout's kernel against revision REV (default HEAD, so
# uncommitted changes are "new" and the last commit is "old").
#
# Usage, from anywhere:
#   benches/ab/ab.sh [REV] -- N ROUNDS BACKENDS KS LAYOUT STREAMS [q]
#   benches/ab/ab.sh HEAD -- 10000 15 avx2,sse2 1,4,8 staggered p,pn
#   benches/ab/ab.sh HEAD~1 -- 10000 11 avx2 1 staggered p,pn q     # u8 + Unorm16
#   AB_COUNTS=counts.bin benches/ab/ab.sh HEAD -- 3273 15 avx2 4 staggered pn  # compacted
# AB_COUNTS names a file of one count byte per vertex (repeated to N): slots past a
# vertex's count get weight 0, and both revisions run `CompactBuffer` + `skin_compact`.
# Only the skinning loop is timed (view and compaction set-up are outside the clock).
# AB_J8=1: u8 joints with f32 weights (instead of u16 joints).
# AB_PAIR=1 (with `q`): old runs u16 joints + f32 weights (the u16n weights dequantised),
# new runs u8 joints + u16n weights: the two type pairs side by side, same bits.
# AB_BOUNDS=1: both revisions also compute the box of the positions (`with_bounds`).
# AB_NOBITS=1: skip the bit check (for an experiment that changes the arithmetic on
# purpose, such as a fused multiply-add blend; never for a change to keep).
# AB_VB=1: both revisions skin into a packed interleaved vertex buffer (`skin_vertex_buffer`,
# u16 joints and f32 weights) instead of output planes.
# LAYOUT: staggered (planes 340 bytes apart modulo 4 KiB) or aligned (every plane at
# the same page offset). The run is pinned with `taskset -c 1` when taskset exists.
# Every cell checks that both revisions give the same bits before it is timed (unless AB_NOBITS); a
# ratio is new ÷ old, the median of per-round ratios (the order alternates per round).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
rev=HEAD
if [ "$#" -gt 0 ] && [ "$1" != "--" ]; then rev=$1; shift; fi
[ "${1:-}" = "--" ] && shift
old=$root/target/ab-old
rm -rf "$old" && mkdir -p "$old"
git -C "$root" archive "$rev" | tar -x -C "$old"
# `tar` keeps the commit's mtimes, and cargo decides by mtime whether a path dependency
# changed: an older REV than the last run's would otherwise reuse the last run's build.
find "$old" -type f -exec touch {} +
sed -i 's/^name = "skinning"$/name = "skinning_old"/' "$old/Cargo.toml"
echo "old: $(git -C "$root" rev-parse --short "$rev"); new: the working tree of $root"
cargo build --release --quiet --manifest-path "$root/benches/ab/Cargo.toml" --target-dir "$root/target/ab"
bin=$root/target/ab/release/skinning-ab
if command -v taskset >/dev/null; then exec taskset -c 1 "$bin" "$@"; else exec "$bin" "$@"; fi
