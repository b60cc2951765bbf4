#!/usr/bin/env bash
# Builds the C library into $CARGO_TARGET_DIR/capi (default target/capi), Linux/ELF:
#
#   libskinning.a   one relocatable object whose only global symbols are the
#                   skinning_* functions of include/skinning.h
#   libskinning.so  the cdylib (rustc already exports only those)
#   link-flags.txt  the system libraries a static link needs
#
# Why the extra step for the static library: a Rust staticlib is an archive of the
# crate's object files and all of std's, core's and compiler-builtins', and every
# symbol they share between them is global: some 15,000 (mangled Rust symbols, and
# unmangled compiler-builtins ones such as __udivti3 that libgcc defines too). So the
# archive is linked into one object (ld -r, dropping what the API does not reach),
# everything but the API is made local (objcopy --keep-global-symbols) and the
# embedded LLVM bitcode, which no C linker uses, is removed. Then the library cannot
# clash with the engine, libgcc, or another Rust static library in the same program.
#
# Usage: bash capi/build.sh [--profile NAME] [--no-build]
#   --profile NAME  the cargo profile (default release)
#   --no-build      use what an earlier cargo command built for that profile (.ci/capi
#                   does, after `cargo test --workspace --no-run` built the test profile)
# It prints the exported symbols and fails if they are not exactly the header's
# functions.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

profile=release
build=1
while [ $# -gt 0 ]; do
    case "$1" in
    --profile) profile="$2"; shift 2 ;;
    --no-build) build=0; shift ;;
    *) echo "usage: $0 [--profile NAME] [--no-build]" >&2; exit 2 ;;
    esac
done
case "$profile" in
release) dir=release ;;
dev | test) dir=debug ;;
*) dir="$profile" ;;
esac

target="${CARGO_TARGET_DIR:-target}"
out="$target/capi"
mkdir -p "$out"

if [ "$build" = 1 ]; then
    cargo build --profile "$profile" -p skinning-capi --lib
    libs="$target/$dir"
else
    # A library built as a dependency of tests is not copied up from deps/.
    libs="$target/$dir/deps"
fi

raw="$libs/libskinning_capi.a"
# The API: every function the header declares.
grep -oE '\bskinning_[a-z0-9_]+\(' capi/include/skinning.h | tr -d '(' | sort -u >"$out/symbols.txt"

roots=()
while read -r sym; do roots+=(-u "$sym"); done <"$out/symbols.txt"
ld -r --gc-sections "${roots[@]}" "$raw" -o "$out/skinning.o"
objcopy --remove-section=.llvmbc --remove-section=.llvmcmd \
    --keep-global-symbols="$out/symbols.txt" "$out/skinning.o"
rm -f "$out/libskinning.a"
ar rcs "$out/libskinning.a" "$out/skinning.o"
rm -f "$out/skinning.o"
cp "$libs/libskinning_capi.so" "$out/libskinning.so"
# What rustc reports for a static link of std on linux-gnu (--print native-static-libs).
echo "-lgcc_s -lutil -lrt -lpthread -lm -ldl -lc" >"$out/link-flags.txt"

# The check: the defined global symbols of both libraries are exactly the header's
# functions, and all of them are code.
fail=0
static_globals=$(nm -g --defined-only "$out/libskinning.a" | awk 'NF == 3 { print $2, $3 }' | sort -k2)
dynamic_globals=$(nm -D --defined-only "$out/libskinning.so" | awk 'NF == 3 { print $2, $3 }' | sort -k2)
expected=$(sed 's/^/T /' "$out/symbols.txt")
if [ "$static_globals" != "$expected" ]; then
    echo "error: libskinning.a exports other symbols than the header's functions:" >&2
    diff <(echo "$expected") <(echo "$static_globals") >&2 || true
    fail=1
fi
if [ "$dynamic_globals" != "$expected" ]; then
    echo "error: libskinning.so exports other symbols than the header's functions:" >&2
    diff <(echo "$expected") <(echo "$dynamic_globals") >&2 || true
    fail=1
fi
raw_count=$(nm -g --defined-only "$raw" 2>/dev/null | grep -c ' [A-Z] ' || true)
echo "nm -g --defined-only $out/libskinning.a (from $raw_count global symbols in the cargo staticlib):"
nm -g --defined-only "$out/libskinning.a"
echo "nm -D --defined-only libskinning.so: $(echo "$dynamic_globals" | wc -l) symbols, the same list: $([ "$dynamic_globals" = "$expected" ] && echo yes || echo NO)"
ls -l "$out/libskinning.a" "$out/libskinning.so"
exit "$fail"
