#!/bin/bash
# The runs behind docs/results.md: two workers (one per core) take jobs from a queue,
# train with gantry-train and evaluate with gantry-eval. Usage:
#   benchmarks/gantry_runs.sh [RUNS_DIR]    (default runs/; about 4.5 hours)
# then: python benchmarks/results_table.py RUNS_DIR/*  and  gantry-compare RUNS_DIR/...
set -euo pipefail
runs=${1:-runs}
bin=$(cd "$(dirname "$0")/.." && pwd)/.venv/bin
mkdir -p "$runs"
cd "$runs"
cat > jobs.txt <<'JOBS'
adjusted-full|--approach adjusted --episodes 8700 --seed 0
basic-full|--approach basic --episodes 16000 --seed 0
original-full|--approach original --episodes 41400 --seed 0
origRM2-full|--approach original --preset origRM2 --episodes 35500 --seed 0
basicModel2-full|--approach basic --preset basicModel2 --episodes 8000 --seed 0
adjusted-30min-0|--approach adjusted --minutes 30 --seed 0
adjusted-30min-1|--approach adjusted --minutes 30 --seed 1
adjusted-30min-2|--approach adjusted --minutes 30 --seed 2
original-30min-0|--approach original --minutes 30 --seed 0
original-30min-1|--approach original --minutes 30 --seed 1
original-30min-2|--approach original --minutes 30 --seed 2
adjusted-0|--approach adjusted --minutes 5 --seed 0
basic-0|--approach basic --minutes 5 --seed 0
original-0|--approach original --minutes 5 --seed 0
adjusted-1|--approach adjusted --minutes 5 --seed 1
basic-1|--approach basic --minutes 5 --seed 1
original-1|--approach original --minutes 5 --seed 1
adjusted-2|--approach adjusted --minutes 5 --seed 2
basic-2|--approach basic --minutes 5 --seed 2
original-2|--approach original --minutes 5 --seed 2
adjusted-exact-0|--approach adjusted --crm exact --minutes 5 --seed 0
adjusted-double-0|--approach adjusted --double-dqn --minutes 5 --seed 0
JOBS
worker() {
  while true; do
    # pop the first job under a lock, so that the two workers never take the same one
    job=$(flock jobs.lock bash -c 'l=$(head -n1 jobs.txt); [ -n "$l" ] && sed -i 1d jobs.txt; echo "$l"')
    [ -z "$job" ] && return
    name=${job%%|*}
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
