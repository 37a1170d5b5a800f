#!/usr/bin/env bash
# run_slurm_test.sh CROSSLIGHT SOURCE_DIR: the ctest entry cl_slurm_submit
# (tests/slurm/CMakeLists.txt). Starts a one-node Slurm of its own from Debian's slurm-wlm and
# munge (munged, slurmctld, slurmd with a generated slurm.conf, every file in a temporary
# folder, ports picked free), runs tools/slurm/submit.sh on 2 shards of the 3 small scenes of
# tests/browser/scenes/calibration (32 x 32; one has a deliberate raster failure, so both runs
# exit 1), and checks the merged verdicts against an unsharded run of the same scenes. Every
# daemon is stopped on any exit (trap). Exit 77 (ctest: skipped) only when the Slurm or munge
# programs are not installed. Bounded: each wait has a deadline, and the whole test is ~30 s.
set -euo pipefail
crosslight="$1" src="$2"

for p in munged slurmctld slurmd sbatch scontrol sinfo python3; do
  if ! command -v "$p" >/dev/null && [ ! -x "/usr/sbin/$p" ]; then
    echo "cl_slurm_submit: $p is not installed (Debian: slurm-wlm munge; ./crosslight.sh deps)" >&2
    exit 77
  fi
done
export PATH="$PATH:/usr/sbin"

tmp="$(mktemp -d /tmp/cl-slurm.XXXXXX)"
pids=()
cleanup() {
  local rc=$?
  # The jobs first, while slurmd still runs to end their steps (bounded), then the daemons,
  # newest first. Our SLURM_CONF: only this test's private cluster is asked.
  if [ -n "${SLURM_CONF:-}" ]; then
    scancel --quiet --user "$(id -un)" >/dev/null 2>&1 || true
    for _ in $(seq 50); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  for ((k = ${#pids[@]} - 1; k >= 0; k--)); do kill "${pids[k]}" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ]; then
    for log in "$tmp"/*.log "$tmp"/jobs/*.log; do
      [ -f "$log" ] && { echo "--- $log" >&2; tail -n 30 "$log" >&2; }
    done
  fi
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# Waits up to $1 seconds for the command after it to succeed.
wait_for() {
  local deadline=$((SECONDS + $1)); shift
  until "$@" >/dev/null 2>&1; do
    [ "$SECONDS" -lt "$deadline" ] || { echo "cl_slurm_submit: timed out waiting for: $*" >&2; return 1; }
    sleep 0.2
  done
}

# munge: a key of our own, its socket in the temporary folder.
mkdir -m 700 "$tmp/munge"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munge_socket="$tmp/munge/munge.socket"
munged --foreground --force --key-file="$tmp/munge/munge.key" --socket="$munge_socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munged.log" \
  --seed-file="$tmp/munge/munge.seed" 2>>"$tmp/munged.log" &
pids+=($!)
wait_for 10 test -S "$munge_socket"

# slurm.conf: this host as controller and its only node, with the CPUs slurmd detects.
ports="$(python3 -c 'import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(" ".join(str(x.getsockname()[1]) for x in s))')"
read -r ctld_port slurmd_port <<<"$ports"
host="$(hostname -s)"
cpus="$(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' | head -1)"
user="$(id -un)"
mkdir -p "$tmp/state" "$tmp/spool" "$tmp/jobs"
export SLURM_CONF="$tmp/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=cltest
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
NodeName=$host CPUs=${cpus:-1} State=UNKNOWN
PartitionName=cltest Nodes=$host Default=YES MaxTime=10 State=UP
CONF
slurmctld -D -i 2>>"$tmp/slurmctld.log" &
pids+=($!)
slurmd -D 2>>"$tmp/slurmd.log" &
pids+=($!)
# The node is up once it registered and is idle (not down or drained).
wait_for 30 bash -c "sinfo -h -N -o %t | grep -qx idle"

# The unsharded run, then the same scenes through the submit script.
cp -r "$src/tests/browser/scenes/calibration" "$tmp/scenes"
rc=0
(cd "$tmp" && "$crosslight" --cache "$tmp/cache" validate scenes --out whole --history whole.sqlite \
  --no-progress 2>"$tmp/whole.log") || rc=$?
[ "$rc" -eq 1 ] || { echo "cl_slurm_submit: the unsharded run exited $rc, expected 1" >&2; exit 1; }
rc=0
(cd "$tmp" && timeout 60 "$src/tools/slurm/submit.sh" --shards 2 --work "$tmp/jobs" \
  --cache "$tmp/cache" --crosslight "$crosslight" --sbatch --time=2 --wait scenes \
  2>"$tmp/submit.log") || rc=$?
[ "$rc" -eq 1 ] || { echo "cl_slurm_submit: the merge exited $rc, expected 1" >&2; exit 1; }
for i in 1 2; do
  [ -f "$tmp/jobs/shard-$i/results.json" ] || { echo "cl_slurm_submit: shard $i wrote no report" >&2; exit 1; }
done
python3 - "$tmp/whole/results.json" "$tmp/jobs/report/results.json" <<'PY'
import json, sys
def cells(path):
    j = json.load(open(path))
    c = sorted((s["name"], c["method"], c["against"], c["kind"], c["verdict"])
               for s in j["scenes"] for c in s["comparisons"])
    return j["totals"], c
whole, merged = cells(sys.argv[1]), cells(sys.argv[2])
if whole != merged:
    sys.exit(f"cl_slurm_submit: merged verdicts differ:\n unsharded {whole}\n merged    {merged}")
print(f"cl_slurm_submit: 2 shards merged = unsharded: {merged[0]}")
PY
