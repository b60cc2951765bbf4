#!/usr/bin/env bash
# Builds the page's two wasm modules into web/pkg/: skinning_web_simd128.wasm (with
# `-C target-feature=+simd128`: the Simd128 backend) and skinning_web_scalar.wasm
# (without it: the Scalar backend), both for wasm32-unknown-unknown with the `wasm`
# profile (release, the skinning crate at opt-level 2: web/Cargo.toml says why).
#
# Usage:        web/build.sh            (then: python3 -m http.server -d web 8000)
# Environment:  WEB_TARGET_DIR  cargo's target dir (default: target/web in the repo)
#               RUSTFLAGS       ignored: each build sets its own
#               WEB_RUSTFLAGS   added to both builds' flags (.ci/web: -D warnings)
# Idempotent: a second run only re-links what changed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
target_dir=${WEB_TARGET_DIR:-$PWD/../target/web}
rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || rustup target add wasm32-unknown-unknown
mkdir -p pkg
for build in simd128 scalar; do
    flags=${WEB_RUSTFLAGS:-}
    [ "$build" = simd128 ] && flags="$flags -C target-feature=+simd128"
    # Both builds share one target dir: cargo keys each artifact by its RUSTFLAGS, so
    # switching back and forth rebuilds nothing, and the host-side proc macros are
    # built once.
    RUSTFLAGS="$flags" cargo build --profile wasm --locked --lib --target wasm32-unknown-unknown \
        --target-dir "$target_dir/wasm"
    cp "$target_dir/wasm/wasm32-unknown-unknown/wasm/skinning_web.wasm" \
        "pkg/skinning_web_$build.wasm"
    echo "web/pkg/skinning_web_$build.wasm: $(wc -c <"pkg/skinning_web_$build.wasm") bytes"
done
