#!/usr/bin/env bash
# kiln finish as a Slurm job array against a real slurmctld + slurmd started
# here on localhost (Debian's slurm-wlm and munge): `kiln jobs slurm` writes
# the script, `sbatch --wait` runs 3 array tasks, and the tasks' images
# together equal one process's images exactly. Exits 77 (skipped) only where
# Slurm or munge is not installed; daemons that are installed but do not
# start are a failure.
# Usage: check_slurm_finish.sh KILN
set -uo pipefail
kiln=$1
for tool in slurmctld slurmd sbatch munged; do
  command -v "$tool" >/dev/null 2>&1 || [ -x "/usr/sbin/$tool" ] || { echo "skip: $tool is not installed"; exit 77; }
done
work=$(mktemp -d)
D=$work/slurm
export SLURM_CONF=$D/slurm.conf
started_munge=0
cleanup() {
  for pf in "$D/slurmd.pid" "$D/slurmctld.pid"; do
    [ -f "$pf" ] && kill -TERM "$(cat "$pf")" 2>/dev/null
  done
  for pf in "$D/slurmd.pid" "$D/slurmctld.pid"; do
    for _ in $(seq 1 50); do [ -f "$pf" ] && kill -0 "$(cat "$pf")" 2>/dev/null || break; sleep 0.1; done
  done
  [ "$started_munge" = 1 ] && [ -f /run/munge/munged.pid ] && kill -TERM "$(cat /run/munge/munged.pid)" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$D/state" "$D/spool" "$D/log"
host=$(hostname -s)
cat > "$SLURM_CONF" <<CONF
ClusterName=kilntest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=6817
SlurmdPort=6818
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
MinJobAge=300
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  install -d -o munge -g munge -m 0755 /run/munge 2>/dev/null
  runuser -u munge -- /usr/sbin/munged || { echo "FAIL: munged is installed but does not start"; exit 1; }
  started_munge=1
fi
/usr/sbin/slurmctld -f "$SLURM_CONF" || { echo "FAIL: slurmctld is installed but does not start"; tail -5 "$D/log/slurmctld.log"; exit 1; }
/usr/sbin/slurmd -f "$SLURM_CONF" || { echo "FAIL: slurmd is installed but does not start"; tail -5 "$D/log/slurmd.log"; exit 1; }
state=""
for _ in $(seq 1 60); do
  state=$(sinfo -h -N -o '%T' 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || { echo "FAIL: the Slurm node did not become idle ($state)"; tail -5 "$D/log/slurmd.log"; exit 1; }

set -e
"$kiln" demo --out "$work/demo" --gallery --no-movie --dumps 2 --grid 24 --image 64x48 --bricks 2x1x1 >/dev/null 2>&1
one=$("$kiln" finish "$work/demo/dumps" --out "$work/one" 2>&1 | tail -1)
"$kiln" jobs slurm "$work/demo/dumps" --out "$work/array" --tasks 3 --script "$work/finish.sbatch" >/dev/null
sbatch --wait --quiet "$work/finish.sbatch" || { echo "the array job failed:"; cat "$work/array/logs/"*; exit 1; }
logs=$(ls "$work/array/logs" | wc -l)
[ "$logs" -eq 3 ] || { echo "expected 3 task logs, found $logs"; exit 1; }
# The tasks' shares partition the work: their items and images written add
# up to the one process's, so none was done by two tasks or by none.
total() { sed -n "s/$1/\\1/p" | paste -sd+ | bc; }
for what in 'finished \([0-9][0-9]*\) of.*' '.* \([0-9][0-9]*\) images written.*'; do
  tasks=$(cat "$work/array/logs/"* | total "$what")
  alone=$(total "$what" <<<"$one")
  [ -n "$alone" ] && [ "$tasks" = "$alone" ] || {
    echo "the tasks did $tasks where one process did $alone ($what):"; echo "$one"; cat "$work/array/logs/"*; exit 1; }
done
diff <(cd "$work/one" && ls) <(cd "$work/array" && ls | grep -v '^logs$') || { echo "the array wrote other files"; exit 1; }
for f in "$work/one"/*.png; do "$kiln" compare "$f" "$work/array/$(basename "$f")" --tolerance 0 >/dev/null; done
# Every task did some of the work.
for log in "$work/array/logs/"*; do grep -q "finished [1-9]" "$log" || { echo "$log: the task did nothing"; cat "$log"; exit 1; }; done
echo "kiln finish as a 3-task Slurm array (real slurmctld/slurmd on localhost) matches one process"
