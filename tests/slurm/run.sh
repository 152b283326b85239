#!/usr/bin/env bash
# The batch on a real Slurm (.ci/run calls this after the cargo tests): starts a single-node Slurm
# from Debian's packages (munge, slurmctld, slurmd; loopback only, its own config and ports),
# submits track-array.sbatch as an array over three small synthetic takes, kills one array task
# part-way, submits it again, and checks that every take ends with the outputs of a serial batch.
# Its daemons and files go whatever happens. Needs root (the daemons) and a built binary:
#   bash tests/slurm/run.sh [BINARY]      (default target/release/vk-posetrack)
set -euo pipefail
bin=$(realpath "${1:-target/release/vk-posetrack}")
here=$(cd "$(dirname "$0")" && pwd)
for t in munged slurmctld slurmd sbatch squeue scancel; do
  command -v "$t" >/dev/null || { echo "slurm test: $t missing (apt install munge slurmctld slurmd slurm-client; .ci/setup does)" >&2; exit 1; }
done
work=$(mktemp -d)
export SLURM_CONF=$work/slurm.conf
started_munge=
cleanup() {
  for p in "$work"/ctld.pid "$work"/d.pid; do
    [ -f "$p" ] && kill "$(cat "$p")" 2>/dev/null || true
  done
  [ -n "$started_munge" ] && pkill -x munged 2>/dev/null || true
  sleep 1
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "slurm test: $*" >&2; for l in "$work"/*.log "$work"/runs/*.out; do [ -f "$l" ] && { echo "--- $l"; tail -20 "$l"; } >&2; done; exit 1; }

host=$(hostname -s)
mkdir -p "$work/state" "$work/spool"
cat >"$SLURM_CONF" <<EOF
ClusterName=vkci
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/ctld.pid
SlurmdPidFile=$work/d.pid
SlurmctldLogFile=$work/ctld.log
SlurmdLogFile=$work/d.log
SlurmctldPort=26917
SlurmdPort=26918
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=vkci Nodes=ALL Default=YES MaxTime=60 State=UP
EOF
if ! pgrep -x munged >/dev/null; then
  mkdir -p /run/munge && chown munge:munge /run/munge
  [ -f /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || /usr/sbin/create-munge-key -f; chown munge:munge /etc/munge/munge.key; }
  runuser -u munge -- munged
  started_munge=1
fi
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 1; done
sinfo -h -o %t | grep -q idle || fail "the node did not come up"

# Three takes; the second longer, so that it can be killed part-way.
cd "$work"
for t in a:0..3 b:0..12 c:5..8; do
  "$bin" synth --out "cap_${t%%:*}" --cameras 3 --width 96 --height 80 --frames "${t#*:}" >/dev/null
done
printf '[[take]]\nname = "a"\ncapture = "cap_a"\n\n[[take]]\nname = "b"\ncapture = "cap_b"\n\n[[take]]\nname = "c"\ncapture = "cap_c"\n' >takes.toml
flags=(--backend cpu --particles 4 --passes 1 --first-passes 1)
"$bin" batch takes.toml --out serial "${flags[@]}" >/dev/null 2>&1 || fail "the serial batch failed"

# The node has no GPU: the script's GPU request is left out here, nothing else changes.
grep -v -- '--gres=gpu' "$here/track-array.sbatch" >array.sbatch
mkdir runs
submit() { VK_POSETRACK=$bin sbatch --parsable --cpus-per-task=1 --output="runs/%A_%a.out" --array="$1" array.sbatch takes.toml runs --shards 3 "${flags[@]}"; }
wait_job() { for _ in $(seq 300); do [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0; sleep 1; done; fail "job $1 did not end"; }
job=$(submit 0-2)
lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
for _ in $(seq 600); do [ "$(lines runs/b/.vk-posetrack.checkpoint)" -ge 4 ] && break; sleep 0.1; done
[ "$(lines runs/b/.vk-posetrack.checkpoint)" -ge 4 ] || fail "take b never got going"
scancel --signal=KILL "${job}_1"
wait_job "$job"
[ -f runs/b/poses.json ] && fail "take b finished before it was killed"
[ -f runs/b/.vk-posetrack.checkpoint ] || fail "the killed take left no checkpoint"
job2=$(submit 1)
wait_job "$job2"
grep -q '| b | resumed |' runs/"${job2}"_1.out || fail "take b was not resumed"
for t in a b c; do
  # joints.c3d is left out: c3dio writes its parameters in hash-map order, which differs from run
  # to run (tests/batch.rs compares what it holds).
  for f in motion.bvh joints.csv joints.trc angles.mot joints.json; do
    cmp -s "serial/$t/$f" "runs/$t/$f" || fail "take $t: $f differs from the serial run's"
  done
  diff <(grep -v '"seconds"' "serial/$t/poses.json") <(grep -v '"seconds"' "runs/$t/poses.json") >/dev/null ||
    fail "take $t: poses.json differs from the serial run's"
done
echo "slurm test: 3 takes over a 3-task array, task 1 killed and submitted again: outputs identical to a serial batch"
