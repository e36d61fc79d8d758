#!/usr/bin/env bash
# Builds the C ABI in release mode and runs the C test program against the
# static library, by hand (`cargo test -p minicell-ffi` does the same, plus
# the shared library, C++ and the guide's programs).
set -euo pipefail
cd "$(dirname "$0")/../../.."
target="${CARGO_TARGET_DIR:-target}"
cargo build --release -p minicell-ffi --quiet
mkdir -p "$target/c-test"
"${CC:-cc}" -std=c11 -pedantic -Wall -Wextra -Werror -O2 -I ffi/include ffi/tests/c/test.c \
    "$target/release/libminicell_ffi.a" -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc \
    -o "$target/c-test/test"
"$target/c-test/test"
