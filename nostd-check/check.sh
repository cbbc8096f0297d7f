#!/bin/sh
# Builds the bare no_std consumer of the generated code and checks that the generated code
# contributes no panic path: the objects of this crate and of `generated` in the release
# staticlib (LTO) must define and reference no symbol containing `panic`.
set -eu
cd "$(dirname "$0")"
cargo build --release --manifest-path Cargo.toml
lib=target/release/libnostd_check.a
# The staticlib also bundles libcore and compiler_builtins objects, which define panic
# machinery whether or not it is used; only the crate's own object (LTO merges
# `generated` into it) is checked.
objs=$(ar t "$lib" | grep -E '^nostd_check' || true)
if [ -z "$objs" ]; then
    echo "nostd-check: no nostd_check object in $lib" >&2
    exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && ar x "$OLDPWD/$lib" $objs)
found=$(cd "$tmp" && nm $objs | grep -i panic || true)
if [ -n "$found" ]; then
    echo "nostd-check: panic symbols in the generated code:" >&2
    echo "$found" >&2
    exit 1
fi
echo "nostd-check: ok, no panic symbols in $objs"
