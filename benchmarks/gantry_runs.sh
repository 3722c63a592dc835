#!/bin/bash
# The runs behind docs/results.md: two workers (one per core) take jobs (NAME|ARGUMENTS
# lines) from a jobs file, train with gantry-train and evaluate with gantry-eval. Usage:
#   benchmarks/gantry_runs.sh [RUNS_DIR] [JOBS_FILE]
# (defaults runs/ and benchmarks/jobs/thesis.txt, about 4.5 hours; benchmarks/jobs/
# learn-fast.txt: the fast preset, the tabular learner, 20-minute thesis runs, about an
# hour), then: python benchmarks/results_table.py RUNS_DIR/*  and  gantry-compare ...
set -euo pipefail
runs=${1:-runs}
jobs=$(realpath "${2:-$(dirname "$0")/jobs/thesis.txt}")
bin=$(cd "$(dirname "$0")/.." && pwd)/.venv/bin
mkdir -p "$runs"
cd "$runs"
grep -v '^#' "$jobs" > jobs.txt
worker() {
  while true; do
    # pop the first job under a lock, so that the two workers never take the same one
    job=$(flock jobs.lock bash -c 'l=$(head -n1 jobs.txt); [ -n "$l" ] && sed -i 1d jobs.txt; echo "$l"')
    [ -z "$job" ] && return
    name=${job%%|*}
    # a run folder is never trained into twice
    [ -e "$name" ] && { echo "$(date +%T) $name exists: skipped" >> queue.log; continue; }
    echo "$(date +%T) worker $1: $name" >> queue.log
    # shellcheck disable=SC2086  # the job's arguments are meant to split
    /usr/bin/time -f "%e s wall, %U s user" "$bin/gantry-train" ${job#*|} --out "$name" \
      > "$name.train.log" 2>&1
    "$bin/gantry-eval" "$name" > "$name.eval.log" 2>&1
  done
}
worker 1 &
worker 2 &
wait
echo "$(date +%T) all runs done" >> queue.log
