#!/bin/sh
# Builds the example firmware crate (a user's crate outside the workspace, its model
# compiled by sprung-build) as a release staticlib with panic = "abort", checks that its own
# object (LTO merges the emitted model into it) defines and references no symbol containing
# `panic`, then links the C program tests/host.c with it and runs it. The target folder is nostd-check's, so that the build-time crates
# (sprung-build, codegen, model-dsl, syn, nalgebra) are built once for both checks.
set -eu
cd "$(dirname "$0")"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-../../nostd-check/target}"
cargo build --release --manifest-path Cargo.toml
lib="$CARGO_TARGET_DIR/release/libfirmware.a"
# The staticlib also bundles libcore and compiler_builtins objects, which define panic
# machinery whether or not it is used; only the crate's own object is checked.
objs=$(ar t "$lib" | grep -E '^firmware' || true)
if [ -z "$objs" ]; then
    echo "firmware: no firmware object in $lib" >&2
    exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
lib=$(cd "$(dirname "$lib")" && pwd)/$(basename "$lib")
(cd "$tmp" && ar x "$lib" $objs)
for sym in truck_seat_block_f32 truck_seat_block_f64; do
    if ! (cd "$tmp" && nm $objs | grep -q " T $sym\$"); then
        echo "firmware: $sym is not exported by $objs" >&2
        exit 1
    fi
done
found=$(cd "$tmp" && nm $objs | grep -i panic || true)
if [ -n "$found" ]; then
    echo "firmware: panic symbols in the firmware object:" >&2
    echo "$found" >&2
    exit 1
fi
"${CC:-cc}" -std=c99 -Wall -Wextra -Werror -O2 -o "$tmp/host" tests/host.c "$lib" -lm
"$tmp/host"
echo "firmware: ok, no panic symbols in $objs; the C API works"
