#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `twincal sweep --slurm` on a real single-node Slurm cluster (label `slurm`).
# Usage: slurm_sweep_test.sh TWINCAL SOURCE_DIR WORK_DIR
#
# Installs Debian's slurm-wlm and munge when missing (as root), starts munged, slurmctld and
# slurmd on localhost from a generated slurm.conf in a temporary folder (own ports, own munge
# socket, own state: it leaves alone any cluster already running on the machine), then:
#  1. submits a 2 strategies x 2 seeds sweep of planar2r with sbatch and checks that
#     `twincal report` gathers exactly what the local `twincal sweep` of the same sweep gives
#     (sweep_curve.csv byte for byte: every metric of every run, 17 digits);
#  2. deletes one task's run directory and another's results.json, re-submits the whole
#     array, and checks that only those two ran again (the others' files untouched);
#  3. kills one task with SIGKILL in the middle of its run, checks the report lists it as
#     unfinished, re-submits it and checks it resumed from its journal to the same metrics.
# Exits 77 (ctest skip) when Slurm cannot be installed or started here.
set -uo pipefail
tc="$(realpath "$1")"
src="$(realpath "$2")"
work="$3"
SKIP=77
budget=100  # a 2R run of 100 takes about 1 s on an idle core: time to kill one halfway (3.)

log() { echo "slurm_sweep_test: $*"; }
skip() { log "SKIP: $*"; exit $SKIP; }
fail() { log "FAIL: $*"; exit 1; }

need_install=0
for b in sbatch slurmctld slurmd munged scancel squeue sqlite3; do
  command -v "$b" >/dev/null 2>&1 || [ -x "/usr/sbin/$b" ] || need_install=1
done
if [ $need_install = 1 ]; then
  [ "$(id -u)" = 0 ] || skip "slurm-wlm/munge not installed and not root"
  log "installing slurm-wlm munge sqlite3"
  export DEBIAN_FRONTEND=noninteractive
  { apt-get update -qq && apt-get install -y -qq --no-install-recommends slurm-wlm munge sqlite3; } \
    >/dev/null 2>&1 || skip "apt-get install slurm-wlm munge failed"
fi
export PATH="$PATH:/usr/sbin"
[ "$(id -u)" = 0 ] || skip "the test cluster runs its daemons as root"

rm -rf "$work"
mkdir -p "$work"
work="$(realpath "$work")"
c="$(mktemp -d /tmp/twincal-slurm.XXXXXX)"  # short: the munge socket path has a length limit
chmod 755 "$c"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  rm -rf "$c"
}
trap cleanup EXIT

# munged with its own key, socket and files.
dd if=/dev/urandom of="$c/munge.key" bs=1024 count=1 status=none
chmod 400 "$c/munge.key"
mkdir -m 700 "$c/munge"
munged --key-file="$c/munge.key" --socket="$c/munge/socket" --pid-file="$c/munge/pid" \
  --log-file="$c/munge/log" --seed-file="$c/munge/seed" --force >/dev/null 2>&1 ||
  skip "munged does not start: $(cat "$c/munge/log" 2>/dev/null | tail -3)"
pids+=("$(cat "$c/munge/pid")")

free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
ctld_port="$(free_port)"
slurmd_port="$(free_port)"
[ "$ctld_port" != "$slurmd_port" ] || slurmd_port=$((slurmd_port + 1))
mem_mb=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 8 / 10))
host="$(hostname -s)"
mkdir -p "$c/state" "$c/spool"
export SLURM_CONF="$c/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=twincaltest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$c/munge/socket
StateSaveLocation=$c/state
SlurmdSpoolDir=$c/spool
SlurmctldPidFile=$c/slurmctld.pid
SlurmdPidFile=$c/slurmd.pid
SlurmctldLogFile=$c/slurmctld.log
SlurmdLogFile=$c/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SlurmdParameters=config_overrides
KillWait=2
NodeName=twincal-node NodeAddr=127.0.0.1 CPUs=2 RealMemory=$mem_mb State=UNKNOWN
PartitionName=twincal Nodes=twincal-node Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -i -f "$SLURM_CONF" || skip "slurmctld does not start: $(tail -5 "$c/slurmctld.log" 2>/dev/null)"
sleep 1
[ -f "$c/slurmctld.pid" ] && pids+=("$(cat "$c/slurmctld.pid")")
slurmd -N twincal-node -f "$SLURM_CONF" || skip "slurmd does not start: $(tail -5 "$c/slurmd.log" 2>/dev/null)"
sleep 1
[ -f "$c/slurmd.pid" ] && pids+=("$(cat "$c/slurmd.pid")")
t0=$(date +%s)
until sinfo -h -N -o '%T' 2>/dev/null | grep -qE '^idle'; do
  if [ $(($(date +%s) - t0)) -gt 30 ]; then
    log "slurmctld log:"; tail -20 "$c/slurmctld.log"; log "slurmd log:"; tail -20 "$c/slurmd.log"
    skip "the node did not become idle within 30 s ($(sinfo -h -N -o '%T %E' 2>&1))"
  fi
  sleep 0.5
done
log "cluster up in $(($(date +%s) - t0)) s: $(sinfo -h -N -o '%N %T %c CPUs %m MB')"

sweep="$work/slurm_sweep"
local_sweep="$work/local_sweep"
scenario="$src/scenarios/planar2r.yaml"
args=(--strategies gp-ucb,random --seeds 2 --budget $budget)

# Bad --time / --mem are refused at the boundary with exit 2 and nothing written.
"$tc" sweep "$scenario" "${args[@]}" --slurm "$work/bad" --time 1:75:00 2>"$work/err.txt"
[ $? = 2 ] && grep -q -- "--time: '1:75:00'" "$work/err.txt" && [ ! -e "$work/bad" ] ||
  fail "--time 1:75:00 not refused with exit 2: $(cat "$work/err.txt")"
"$tc" sweep "$scenario" "${args[@]}" --slurm "$work/bad" --mem 2GB 2>"$work/err.txt"
[ $? = 2 ] && grep -q -- "--mem: '2GB'" "$work/err.txt" && [ ! -e "$work/bad" ] ||
  fail "--mem 2GB not refused with exit 2: $(cat "$work/err.txt")"

"$tc" sweep "$scenario" "${args[@]}" --slurm "$sweep" --time 10:00 --mem 300M ||
  fail "sweep --slurm"
ms() { echo $((($(date +%s%N) - $1) / 1000000)); }
t_local=$(date +%s%N)
"$tc" sweep "$scenario" "${args[@]}" --out "$local_sweep" -j 2 --no-plots --quiet ||
  fail "local sweep"
log "local sweep (-j 2): $(ms "$t_local") ms"

submit() {  # sbatch --wait ARGS...: waits for the array to end
  local t=$(date +%s%N)
  timeout 600 sbatch --wait --quiet "$@" "$sweep/sweep.sbatch" || log "sbatch --wait: exit $? (a task failed?)"
  log "sbatch --wait $*: $(ms "$t") ms"
}
same_as_local() {
  "$tc" report "$sweep" --no-plots >"$work/report.txt" 2>&1 ||
    fail "report exit $?: $(cat "$work/report.txt")"
  cmp "$sweep/sweep_curve.csv" "$local_sweep/sweep_curve.csv" ||
    fail "$1: sweep_curve.csv differs from the local sweep"
  /usr/bin/python3 - "$sweep" "$local_sweep" <<'PY' || fail "$1: sweep.json or results.json differ"
import json, sys, pathlib
a, b = (pathlib.Path(p) for p in sys.argv[1:])
def metrics(m):  # every metric but the wall time
    return [{k: v for k, v in x.items() if k != "seconds"} for x in (m if isinstance(m, list) else [m])]
sa, sb = (json.loads((d / "sweep.json").read_text()) for d in (a, b))
for name, e in sb["strategies"].items():
    f = sa["strategies"][name]
    for k in ("runs_ok", "final_position_rms_mean", "final_position_rms_median"):
        assert f[k] == e[k], (name, k, f[k], e[k])
    assert [r["state"] for r in f["runs"]] == ["done"] * len(e["runs"])
    for r in e["runs"]:
        ra = json.loads((a / name / f"seed-{r['seed']}" / "results.json").read_text())
        rb = json.loads((b / name / f"seed-{r['seed']}" / "results.json").read_text())
        for k in ("initial", "final", "curve"):
            assert metrics(ra[k]) == metrics(rb[k]), (name, r["seed"], k)
PY
}

# 1. The whole array.
submit
same_as_local "first submission"
log "1. slurm sweep == local sweep (4 runs, every metric)"

# 2. Delete a run directory (task 3: random, seed 2) and a results.json (task 0: gp-ucb,
#    seed 1); re-submit everything: only those two run.
stamp() { stat -c '%Y.%y' "$sweep/$1/results.json"; }
keep1="$(stamp random/seed-1)"
keep2="$(stamp gp-ucb/seed-2)"
rm -rf "$sweep/random/seed-2"
rm -f "$sweep/gp-ucb/seed-1/results.json"
"$tc" report "$sweep" --no-plots >"$work/report.txt" 2>&1
[ $? = 1 ] || fail "report of an incomplete sweep should exit 1: $(cat "$work/report.txt")"
grep -q "missing    task 3 (random, seed 2)" "$work/report.txt" &&
  grep -q "unfinished task 0 (gp-ucb, seed 1): $budget of $budget measurements" "$work/report.txt" &&
  grep -q "sbatch --array=0,3 " "$work/report.txt" ||
  fail "report does not list tasks 0 and 3: $(cat "$work/report.txt")"
rm -f "$sweep"/slurm-logs/*
submit
grep -l "already done" "$sweep"/slurm-logs/* | wc -l | grep -qx 2 ||
  fail "re-submission: expected 2 tasks already done: $(cat "$sweep"/slurm-logs/*)"
grep -q "task 0 (gp-ucb, seed 1.*resuming ($budget of $budget" "$sweep"/slurm-logs/* ||
  fail "task 0 did not resume from its journal: $(cat "$sweep"/slurm-logs/*)"
grep -q "task 3 (random, seed 2.*starting" "$sweep"/slurm-logs/* || fail "task 3 did not start"
[ "$(stamp random/seed-1)" = "$keep1" ] && [ "$(stamp gp-ucb/seed-2)" = "$keep2" ] ||
  fail "a done task was run again"
same_as_local "after re-submission"
log "2. re-submission ran only the deleted tasks 0 and 3; still == local sweep"

# 3. Kill task 2 (gp-ucb, seed 2) with SIGKILL in the middle of its run, then resume it.
rm -rf "$sweep/gp-ucb/seed-2"
job="$(sbatch --parsable --array=2 "$sweep/sweep.sbatch")" || fail "sbatch --array=2"
journal="$sweep/gp-ucb/seed-2/journal.sqlite"
count() { sqlite3 "file:$journal?mode=ro" "select count(*) from measurements" 2>/dev/null || echo 0; }
t0=$(date +%s)
until [ "$(count)" -ge 2 ]; do
  [ $(($(date +%s) - t0)) -lt 120 ] || fail "task 2 wrote no measurements in 120 s"
  sleep 0.05
done
# SIGKILL straight to the task's process: through scancel alone the signal took longer to
# land than an idle machine takes to finish the run. scancel then ends the job step.
pkill -KILL -f "sweep-task $sweep 2\$" || true
scancel --full --signal=KILL "$job"
while squeue -h -j "$job" 2>/dev/null | grep -q .; do sleep 0.2; done
n="$(count)"
log "killed task 2 with $n of $budget measurements journaled"
[ "$n" -lt $budget ] || fail "task 2 finished before the kill landed; raise the budget"
[ ! -e "$sweep/gp-ucb/seed-2/results.json" ] || fail "killed task has results.json"
"$tc" report "$sweep" --no-plots >"$work/report.txt" 2>&1
grep -q "unfinished task 2 (gp-ucb, seed 2): $n of $budget measurements journaled" "$work/report.txt" ||
  fail "report does not list the killed task: $(cat "$work/report.txt")"
rm -f "$sweep"/slurm-logs/*
submit
grep -q "task 2 (gp-ucb, seed 2.*resuming ($n of $budget" "$sweep"/slurm-logs/* ||
  fail "task 2 did not resume: $(cat "$sweep"/slurm-logs/*)"
grep -l "already done" "$sweep"/slurm-logs/* | wc -l | grep -qx 3 ||
  fail "expected the 3 other tasks already done"
same_as_local "after the kill and resume"
log "3. task killed mid-run resumed from its journal; still == local sweep"
log "PASS"
