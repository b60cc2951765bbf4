#!/usr/bin/env bash
# Runs cargo with the `ozz_rs` engine (ozz-animation-rs 0.11.0, the Rust port of
# ozz-animation's runtime) built into the benches: `--cfg skinning_ozz_rs` on nightly.
#
# Usage, from anywhere (arguments go to cargo as they are):
#   benches/ozz-rs.sh run --release --example bench_report
#   benches/ozz-rs.sh bench --bench kernel -- 'skin/pn/k4/.*/10000$'
#   OZZ_DIR=/path/to/ozz-animation benches/ozz-rs.sh run --release \
#       --manifest-path benches/ozz-cpp/Cargo.toml
# Environment:
#   NIGHTLY_TOOLCHAIN   rustup toolchain to use (default: nightly)
#
# Why a script, and not a plain dev-dependency: ozz-animation-rs does not build on
# stable (`#![feature(portable_simd)]`, and glam 0.30's `core-simd` feature), and 0.11.0
# calls `Mask::to_int`, which today's nightly `core::simd` calls `to_simd`. So this copies
# the registry's 0.11.0 to target/ozz-rs/src, applies that rename (four calls in
# src/math.rs, none in the skinning job; nothing else changes) and hands cargo the copy
# as a `[patch]` on the command line. The build goes to its own target directory, and
# the lock files the patch rewrites are put back afterwards. Nothing of ozz-animation-rs
# is committed.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
toolchain=${NIGHTLY_TOOLCHAIN:-nightly}
work=$root/target/ozz-rs
version=0.11.0

# The cfg-gated dev-dependency is in Cargo.lock; `cargo fetch` downloads it.
cargo fetch --manifest-path "$root/Cargo.toml" --quiet
registry=$(ls -d "${CARGO_HOME:-$HOME/.cargo}"/registry/src/*/"ozz-animation-rs-$version" | head -n1)
[ -d "$registry" ] || { echo "error: ozz-animation-rs $version not in the registry" >&2; exit 1; }
mkdir -p "$work"
rm -rf "$work/src"
cp -r "$registry" "$work/src"
chmod -R u+w "$work/src"
sed -i 's/\.to_int()/.to_simd()/g' "$work/src/src/math.rs"

locks=("$root/Cargo.lock" "$root/benches/ozz-cpp/Cargo.lock")
for l in "${locks[@]}"; do
    [ -f "$l" ] && cp "$l" "$work/$(basename "$(dirname "$l")").lock.saved"
done
restore() {
    for l in "${locks[@]}"; do
        saved="$work/$(basename "$(dirname "$l")").lock.saved"
        [ -f "$saved" ] && mv "$saved" "$l"
    done
    return 0
}
trap restore EXIT

RUSTFLAGS="${RUSTFLAGS:-} --cfg skinning_ozz_rs" \
CARGO_TARGET_DIR="$work/target" \
    cargo "+$toolchain" --config "patch.crates-io.ozz-animation-rs.path='$work/src'" "$@"
