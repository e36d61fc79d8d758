#!/bin/bash
# A profile-guided build of the `minicell` command (docs/PERFORMANCE.md §1.16).
#
# It changes no result: Rust does not reassociate floating point, so the
# trajectories are the same bits as the plain release build's (checked in
# §1.16). It needs an `llvm-profdata` that reads the raw profiles of rustc's
# LLVM (`rustc -vV` names it); LLVM 19's reads those of rustc 1.95 (LLVM 22).
#
# usage: docs/perf/pgo_build.sh [LLVM_PROFDATA]   (run from the repository root)
# The result is target/pgo-use/release/minicell.
set -euo pipefail
PROFDATA=${1:-llvm-profdata}
DATA=$(mktemp -d)
trap 'rm -rf "$DATA"' EXIT

# 1. An instrumented build, in a target directory of its own.
RUSTFLAGS="-Cprofile-generate=$DATA/raw" \
  cargo build --release -p minicell-runner --target-dir target/pgo-gen
G=target/pgo-gen/release/minicell

# 2. Training: the scene families the campaigns run (N = 1447), a few
#    thousand sweeps each. The profile records branch and call frequencies,
#    so a short run of each kind of scene is enough.
for s in polar-shear-along polar-no-shear two-arc-shear-perpendicular weakly-spread-shear-x fig-s1-a-a0.01; do
  "$G" run "scenes/$s.toml" --stop-after 3000 -o "$DATA/out-$s" -q
done
"$PROFDATA" merge -o "$DATA/minicell.profdata" "$DATA/raw"

# 3. The optimised build from that profile.
RUSTFLAGS="-Cprofile-use=$DATA/minicell.profdata" \
  cargo build --release -p minicell-runner --target-dir target/pgo-use
echo "built target/pgo-use/release/minicell"
