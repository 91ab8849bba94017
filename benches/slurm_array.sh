#!/usr/bin/env bash
# A chaos map spread over a real Slurm job array and merged, end to end on
# this machine: installs Debian's slurm-wlm and munge (as root), starts
# munged, slurmctld and slurmd on localhost with a configuration of its own,
# runs the map once as the reference, submits it as an array of --shard K/N
# tasks (the job script README.md shows), waits, merges the shards and
# compares the merge with the reference byte for byte. Then it checks the
# failure path: one task made to fail leaves its shard missing, `merge`
# refuses naming it, the task is submitted again alone, and the merge is
# the reference again. Stops the daemons it started; exits non-zero on any
# difference or failure.
#
#   benches/slurm_array.sh [BINARY]     (default: target/release/fullcar, built if missing)
#
# FULLCAR_SLURM_MAP overrides the map's grid (default: a small map that runs
# in a minute on two cores); FULLCAR_SLURM_TASKS the number of shards (4).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-$repo/target/release/fullcar}"
tasks="${FULLCAR_SLURM_TASKS:-4}"
read -r -a map <<< "${FULLCAR_SLURM_MAP:---x frequency:2:6:16 --y d_n:0.5:1.5:8 --max-periods 400}"

say() { printf '== %s\n' "$*"; }
fail() { printf 'slurm_array: %s\n' "$*" >&2; exit 1; }

[ "$(id -u)" = 0 ] || fail "run as root: it installs slurm-wlm and munge and starts their daemons"
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi
if [ ! -x "$bin" ]; then
  say "building $bin"
  (cd "$repo" && cargo build --release)
fi
bin="$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")"

work="$(mktemp -d)"
chmod 755 "$work"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
  done
  rm -rf "$work"
}
trap cleanup EXIT

host="$(hostname -s)"
mkdir -p "$work/state" "$work/spool" "$work/log" "$work/run"
export SLURM_CONF="$work/slurm.conf"
cat > "$SLURM_CONF" <<EOF
ClusterName=fullcar
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=${FULLCAR_SLURM_PORT:-6817}
SlurmdPort=$(( ${FULLCAR_SLURM_PORT:-6817} + 1 ))
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

say "starting munged, slurmctld, slurmd"
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  mkdir -p /run/munge && chown munge:munge /run/munge
  [ -s /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || /usr/sbin/create-munge-key -f; }
  runuser -u munge -- /usr/sbin/munged
  sleep 1
  pids+=("$(cat /run/munge/munged.pid 2>/dev/null || pgrep -n munged)")
fi
slurmctld
for _ in $(seq 50); do [ -s "$work/slurmctld.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmctld.pid")")
slurmd
for _ in $(seq 50); do [ -s "$work/slurmd.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmd.pid")")
for _ in $(seq 100); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 0.2; done
sinfo -h -o %t | grep -q idle || { tail -20 "$work/log/"*; fail "the node did not come up"; }
sinfo

cd "$work/run"
say "the reference: one run"
"$bin" chaos-map "${map[@]}" --backend cpu -q --out whole.csv

# The job script (README.md, "Spreading a run over machines"). FULLCAR_FAIL_TASK
# makes one task fail before it writes, as a crashed node would.
cat > chaos.sbatch <<EOF
#!/bin/bash
#SBATCH --job-name=chaos-map --output=task-%a.log --cpus-per-task=1
if [ "\${FULLCAR_FAIL_TASK:-0}" = "\$SLURM_ARRAY_TASK_ID" ]; then exit 3; fi
"$bin" chaos-map ${map[*]} --backend cpu --threads 1 -q \\
    --shard \${SLURM_ARRAY_TASK_ID}/$tasks --out chaos.part\${SLURM_ARRAY_TASK_ID}.csv
EOF

wait_for() {
  local job="$1"
  for _ in $(seq 3000); do
    [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && return 0
    sleep 0.2
  done
  fail "job $job did not finish in 10 minutes"
}
parts() { for k in $(seq "$tasks"); do [ -e "chaos.part$k.csv" ] && printf '%s ' "chaos.part$k.csv"; done; }

say "an array of $tasks shards, one failing"
job=$(FULLCAR_FAIL_TASK=2 sbatch --parsable --array=1-"$tasks" --export=ALL,FULLCAR_FAIL_TASK=2 chaos.sbatch)
wait_for "$job"
[ ! -e chaos.part2.csv ] || fail "the failed task wrote its shard"
# shellcheck disable=SC2046
if "$bin" merge $(parts) --out merged.csv 2> merge.err; then
  fail "merge accepted the shards with task 2's missing"
fi
grep -q "shard 2/$tasks missing" merge.err || { cat merge.err; fail "merge's refusal does not name the missing shard"; }
echo "merge refused: $(head -1 merge.err)"
[ ! -e merged.csv ] || fail "a refused merge wrote its output"

say "task 2 submitted again alone"
job=$(sbatch --parsable --array=2 --export=ALL,FULLCAR_FAIL_TASK=0 chaos.sbatch)
wait_for "$job"
[ -e chaos.part2.csv ] || { cat task-2.log; fail "the rerun task wrote no shard"; }
# shellcheck disable=SC2046
"$bin" merge $(parts) --out merged.csv
cmp whole.csv merged.csv || fail "the merged shards differ from one run"
echo "the merged array is one run's file byte for byte ($(wc -l < merged.csv) lines, $tasks shards)"
