#!/bin/bash
# Instructions per sweep (callgrind): the difference between 400 and 300
# relaxation sweeps of `error_vs_time trials`, divided by 100, so that the
# set-up and the first, unrelaxed sweeps cancel.
# usage: docs/perf/ir_per_sweep.sh target/release/examples/error_vs_time SCENE [NSHELL]
B=$1; S=$2; NS=${3:-17}
ir() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$B" trials "$S" "$1" 0 0 "$NS" 2>&1 |
    grep -o "Collected : [0-9]*" | grep -o "[0-9]*"
}
a=$(ir 300); b=$(ir 400)
echo "$S nshell=$NS instructions per sweep: $(( (b - a) / 100 ))"
