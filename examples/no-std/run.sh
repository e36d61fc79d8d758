#!/usr/bin/env bash
# Builds the no_std static library and links it into a C program that runs it.
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --quiet
cc -O2 -o target/no-std-demo main.c target/release/libminicell_no_std_example.a -lm
./target/no-std-demo
