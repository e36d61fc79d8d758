#!/bin/bash
# Alternated timing of an older build against this one's two copies of the
# trial code (docs/PERFORMANCE.md §1.18): N = 1447, pinned to CPU 1, the
# order of the three rotated every round so that a drift of the host does
# not favour one of them.
#
#   docs/perf/isa_rounds.sh OLD_PROFILE_SWEEPS [ROUNDS] [SWEEPS]
#
# OLD_PROFILE_SWEEPS: `target/release/examples/profile_sweeps` of the older
# build (e.g. from `git worktree add ../old REV` and `cargo build --release
# --example profile_sweeps` there). Stop everything else first.
set -eu
OLD=$1
R=${2:-6}
S=${3:-2500}
NEW="$(dirname "$0")/../../target/release/examples/profile_sweeps"
uptime
builds=(old portable v3)
for r in $(seq 1 "$R"); do
    for scene in polar bending; do
        for k in 0 1 2; do
            b=${builds[$(((k + r) % 3))]}
            case $b in
                old) out=$(taskset -c 1 "$OLD" $scene "$S") ;;
                portable) out=$(ISA=portable taskset -c 1 "$NEW" $scene "$S") ;;
                v3) out=$(ISA=x86-64-v3 taskset -c 1 "$NEW" $scene "$S") ;;
            esac
            echo "$r $scene $b $(echo "$out" | grep -o '[0-9.]* ms/sweep' | cut -d' ' -f1)"
        done
    done
done
uptime
