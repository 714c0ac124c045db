#!/usr/bin/env bash
# A campaign run for real on Slurm (issue 19): a single-node cluster on this machine, the
# campaign as an array job of scripts/slurm/campaign-array.sbatch plus a dependent merge job of
# scripts/slurm/campaign-merge.sbatch, and the merged metrics.json compared byte for byte with an
# unsharded run's (`cmp`). Done twice: --array=1-4 and --array=3-5 (ids not from 1: K comes
# from SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN + 1). The tasks run `wheeldiag campaign`
# without --shard, so K/N come from the array job's variables; each slice's shard.txt is
# checked against its task id.
#
# Steps: installs the Debian packages slurm-wlm and munge when absent (apt-get; needs root);
# writes a munge key and a minimal slurm.conf into a fresh state folder (no cgroups, no
# systemd: proctrack/linuxproc, task/none, no accounting); starts munged, slurmctld and slurmd
# as root in the background; waits for the node to be idle; submits; waits for the jobs
# (SLURM_CHECK_TIMEOUT seconds in all, default 300). The daemons are stopped and the state
# folder removed on every exit, failure and Ctrl-C included; on failure the tails of the
# daemons' logs and the jobs' outputs are printed first. Daemons left by a run that was
# killed (SIGKILL) are stopped by the next run (found through /var/tmp/wheeldiag-slurm-check.last
# and checked to be ours by their command line). Runs at the same time wait for each other
# (a lock).
#
# Environment: CARGO_TARGET_DIR (default /var/tmp/wheeldiag-target; the release binary is
# built there), WHEELDIAG (a wheeldiag binary to use instead), SLURM_CHECK_TIMEOUT,
# SLURM_CHECK_PORT (slurmctld's port, default 16817; slurmd's is one more), SLURM_CHECK_KEEP=1
# (keep the state folder).
#
#   scripts/slurm-check.sh
set -euo pipefail
cd "$(dirname "$0")/.."
REPO="$PWD"
CAMPAIGN="$REPO/campaigns/slurm-check.toml"
TIMEOUT="${SLURM_CHECK_TIMEOUT:-300}"
PORT="${SLURM_CHECK_PORT:-16817}"
LAST=/var/tmp/wheeldiag-slurm-check.last
NODE=wdcheck
START_S=$SECONDS

say() { echo "== slurm check: $*"; }
fail() {
    echo "FAIL: slurm check: $*" >&2
    exit 1
}

if [[ "$(id -u)" -ne 0 ]]; then
    fail "needs root: it installs packages with apt-get and runs slurmd, which starts jobs only as root (sudo -E $0)"
fi
for v in "$TIMEOUT" "$PORT"; do
    [[ "$v" =~ ^[0-9]+$ ]] || fail "SLURM_CHECK_TIMEOUT and SLURM_CHECK_PORT must be integers (got $v)"
done

# One check at a time on a machine (they would share the ports); the lock is held until this
# shell exits, and not passed on to the daemons, so a run killed with SIGKILL frees it.
exec 9> /var/tmp/wheeldiag-slurm-check.lock
flock -w "$TIMEOUT" 9 || fail "another scripts/slurm-check.sh holds /var/tmp/wheeldiag-slurm-check.lock"

# --- the packages --------------------------------------------------------------------------
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }
missing=()
for p in slurm-wlm munge; do installed "$p" || missing+=("$p"); done
if [[ ${#missing[@]} -gt 0 ]]; then
    say "installing ${missing[*]} from Debian (apt-get)"
    # The packages' own services are not started (this script runs its daemons itself): a
    # policy-rc.d that denies, only while installing and only if there is none.
    policy=""
    if [[ ! -e /usr/sbin/policy-rc.d ]]; then
        policy=/usr/sbin/policy-rc.d
        printf '#!/bin/sh\nexit 101\n' > "$policy"
        chmod +x "$policy"
    fi
    rc=0
    aptlog="$(mktemp "${TMPDIR:-/tmp}/wheeldiag-slurm-check-apt.XXXXXX")"
    {
        DEBIAN_FRONTEND=noninteractive apt-get update -qq &&
            DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
                slurm-wlm munge
    } > "$aptlog" 2>&1 || rc=$?
    [[ -n "$policy" ]] && rm -f "$policy"
    if [[ $rc -ne 0 ]]; then
        tail -n 30 "$aptlog" >&2
        rm -f "$aptlog"
        fail "apt-get could not install ${missing[*]} (exit $rc; its output above)"
    fi
    rm -f "$aptlog"
fi
for c in munged munge unmunge slurmctld slurmd sbatch squeue sinfo scontrol scancel; do
    command -v "$c" >/dev/null || fail "$c not found after installing slurm-wlm and munge"
done

# --- the binary ----------------------------------------------------------------------------
if [[ -n "${WHEELDIAG:-}" ]]; then
    BIN="$(realpath "$WHEELDIAG")"
else
    export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/var/tmp/wheeldiag-target}"
    case "$CARGO_TARGET_DIR" in /*) ;; *) CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR" ;; esac
    cargo build --quiet --locked --release -p wheeldiag --bin wheeldiag
    BIN="$CARGO_TARGET_DIR/release/wheeldiag"
fi
[[ -x "$BIN" ]] || fail "no wheeldiag binary at $BIN"

# --- daemons: start, stop ------------------------------------------------------------------
# Whether DIR/pids lists a live process named NAME whose command line names DIR.
ours_alive() {
    local dir="$1" pid
    [[ -f "$dir/pids" ]] || return 1
    for pid in $(cat "$dir/pids"); do
        [[ -r "/proc/$pid/comm" && "$(cat "/proc/$pid/comm" 2>/dev/null)" == "$2" ]] || continue
        tr '\0' ' ' 2>/dev/null < "/proc/$pid/cmdline" | grep -qF "$dir" && return 0
    done
    return 1
}

# Whether a slurmstepd of the cluster in DIR is alive.
steps_alive() {
    local pid
    for pid in $(pgrep -x slurmstepd); do
        tr '\0' '\n' 2>/dev/null < "/proc/$pid/environ" | grep -qxF "SLURM_CONF=$1/slurm.conf" &&
            return 0
    done
    return 1
}

# Stops the daemons whose pids are listed in DIR/pids, if their command line names DIR (so a
# reused pid is never killed).
stop_daemons() {
    local dir="$1" pid
    [[ -f "$dir/pids" ]] || return 0
    # Jobs still queued or running are cancelled first (all jobs of this private cluster are
    # ours), so that no slurmstepd outlives its slurmd.
    if [[ -f "$dir/slurm.conf" ]] && ours_alive "$dir" slurmctld; then
        SLURM_CONF="$dir/slurm.conf" scancel --quiet --full --user=root 2>/dev/null || true
        for _ in $(seq 50); do
            [[ -z "$(SLURM_CONF="$dir/slurm.conf" squeue -h -o %i 2>/dev/null)" ]] && break
            sleep 0.2
        done
    fi
    # A slurmstepd lingers a moment after its job; while it does, its socket is in slurmd's
    # spool folder (wdcheck_JOB.STEP).
    for _ in $(seq 50); do
        compgen -G "$dir/d/${NODE}_*.*" > /dev/null || break
        sleep 0.2
    done
    # ... and a little longer still (its environment holds SLURM_CONF, slurmd's).
    for _ in $(seq 50); do
        steps_alive "$dir" || break
        sleep 0.2
    done
    # slurmd, then slurmctld, then munged: the reverse of the start.
    for pid in $(tac "$dir/pids"); do
        [[ -r "/proc/$pid/cmdline" ]] || continue
        tr '\0' ' ' 2>/dev/null < "/proc/$pid/cmdline" | grep -qF "$dir" || continue
        kill "$pid" 2>/dev/null || continue
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -KILL "$pid" 2>/dev/null || true
        wait "$pid" 2>/dev/null || true
    done
    rm -f "$dir/pids"
}

if [[ -f "$LAST" ]]; then
    old="$(cat "$LAST")"
    if [[ "$old" == */wheeldiag-slurm-check.* && -d "$old" ]]; then
        say "stopping what an earlier run left in $old"
        stop_daemons "$old"
        rm -rf "$old"
    fi
    rm -f "$LAST"
fi

S="$(mktemp -d "${TMPDIR:-/tmp}/wheeldiag-slurm-check.XXXXXX")"
chmod 700 "$S"
echo "$S" > "$LAST"
JOBS=()

show_logs() {
    local f
    echo "---- state folder $S" >&2
    for f in "$S/slurmctld.log" "$S/slurmd.log" "$S/munged.stdout"; do
        [[ -f "$f" ]] || continue
        echo "---- tail of $f" >&2
        tail -n 30 "$f" >&2
    done
    for f in "$S"/work/*/*.out; do
        [[ -f "$f" ]] || continue
        echo "---- $f" >&2
        tail -n 20 "$f" >&2
    done
    if [[ ${#JOBS[@]} -gt 0 ]] && ours_alive "$S" slurmctld; then
        echo "---- scontrol show job" >&2
        for j in "${JOBS[@]}"; do scontrol -o show job "$j" >&2 2>/dev/null || true; done
        echo "---- sinfo -R" >&2
        sinfo -R >&2 2>/dev/null || true
    fi
}

cleanup() {
    local rc=$?
    trap - EXIT INT TERM
    set +e
    if [[ $rc -ne 0 ]]; then
        case $rc in
            130 | 143) echo "FAIL: slurm check: interrupted (exit $rc); logs follow" >&2 ;;
            *) echo "FAIL: slurm check: exit $rc; logs follow" >&2 ;;
        esac
        show_logs
    fi
    stop_daemons "$S"
    if [[ "${SLURM_CHECK_KEEP:-0}" == 1 ]]; then
        echo "slurm check: state folder kept: $S" >&2
    else
        rm -rf "$S"
        [[ "$(cat "$LAST" 2>/dev/null)" == "$S" ]] && rm -f "$LAST"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Starts a daemon in the foreground mode (-D/-F) in the background; records its pid.
start() {
    local name="$1"
    shift
    "$@" > "$S/$name.stdout" 2>&1 9>&- &
    echo $! >> "$S/pids"
    sleep 0.5
    kill -0 $! 2>/dev/null || fail "$name exited at once: $(tail -n 5 "$S/$name.stdout")"
}

# --- munge ---------------------------------------------------------------------------------
mkdir -p "$S/munge" "$S/ctld" "$S/d" "$S/work"
chmod 700 "$S/munge"
SOCK="$S/munge/munge.socket"
dd if=/dev/urandom of="$S/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$S/munge/munge.key"
say "starting munged, slurmctld and slurmd in $S"
# --force: munged refuses a socket folder under a world-writable one (/tmp) without it.
start munged munged -F --force --socket="$SOCK" --key-file="$S/munge/munge.key" \
    --pid-file="$S/munge/munged.pid" --log-file="$S/munge/munged.log" \
    --seed-file="$S/munge/munged.seed"
for _ in $(seq 50); do [[ -S "$SOCK" ]] && break; sleep 0.1; done
munge -n -S "$SOCK" | unmunge -S "$SOCK" > /dev/null || fail "munge credential round trip failed"

# --- slurm ---------------------------------------------------------------------------------
HOST="$(hostname -s)"
NCPU="$(nproc)"
export SLURM_CONF="$S/slurm.conf"
cat > "$SLURM_CONF" <<EOF
# Written by scripts/slurm-check.sh: one node, root daemons, no cgroups, no systemd.
ClusterName=wdcheck
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
StateSaveLocation=$S/ctld
SlurmdSpoolDir=$S/d
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/slurmctld.log
SlurmdLogFile=$S/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups (a container has no writable cgroup tree and no systemd to delegate one).
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
# The node is what this file says, whatever slurmd finds (sockets, cores, memory).
SlurmdParameters=config_overrides
# A merge whose array failed is cancelled, not left pending forever.
DependencyParameters=kill_invalid_depend
MinJobAge=600
NodeName=$NODE NodeHostname=$HOST NodeAddr=127.0.0.1 CPUs=$NCPU State=UNKNOWN
PartitionName=check Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
start slurmctld slurmctld -D -f "$SLURM_CONF"
# slurmd (and the jobs it starts) at a lower priority: the machine is shared.
start slurmd nice -n 10 slurmd -D -N "$NODE" -f "$SLURM_CONF"

deadline=$((SECONDS + TIMEOUT))
state=""
while :; do
    state="$(sinfo -h -N -n "$NODE" -o %t 2>/dev/null || true)"
    [[ "$state" == idle ]] && break
    ours_alive "$S" slurmctld || fail "slurmctld exited"
    ours_alive "$S" slurmd || fail "slurmd exited"
    [[ $SECONDS -lt $deadline ]] || fail "node $NODE not idle after ${TIMEOUT}s (state: ${state:-none})"
    sleep 0.5
done
say "node $NODE idle ($NCPU CPUs) after $((SECONDS - START_S))s"

# --- the jobs ------------------------------------------------------------------------------
# submit LABEL ARRAY: the array job and its merge, their ids in ARRAY[LABEL] and MERGE[LABEL].
declare -A ARRAY=() MERGE=()
submit() {
    local label="$1" spec="$2" w="$S/work/$1" jid mid
    mkdir -p "$w"
    jid="$(sbatch --parsable --array="$spec" --chdir="$w" --output="$w/array-%A_%a.out" \
        --export="ALL,WHEELDIAG=$BIN" "$REPO/scripts/slurm/campaign-array.sbatch" \
        "$CAMPAIGN" slices)" || fail "sbatch of the array --array=$spec failed"
    jid="${jid%%;*}"
    JOBS+=("$jid")
    mid="$(sbatch --parsable --dependency="afterok:$jid" --chdir="$w" --output="$w/merge-%j.out" \
        --export="ALL,WHEELDIAG=$BIN" "$REPO/scripts/slurm/campaign-merge.sbatch" \
        slices merged)" || fail "sbatch of the merge after job $jid failed"
    mid="${mid%%;*}"
    JOBS+=("$mid")
    ARRAY[$label]="$jid"
    MERGE[$label]="$mid"
    say "--array=$spec: array job $jid, merge job $mid (afterok:$jid)"
}
submit a 1-4
submit b 3-5

# The unsharded run, meanwhile, outside Slurm (no array variables, whatever this shell has).
env -u SLURM_ARRAY_TASK_ID -u SLURM_ARRAY_TASK_MIN -u SLURM_ARRAY_TASK_MAX \
    -u SLURM_ARRAY_TASK_COUNT -u JOB_COMPLETION_INDEX -u AWS_BATCH_JOB_ARRAY_INDEX \
    nice -n 10 "$BIN" -q campaign "$CAMPAIGN" --jobs 1 --out "$S/work/unsharded" ||
    fail "the unsharded run failed"

# Job states, one "TASK STATE REASON" line per job (TASK is the array task id, - for a job
# that is not an array).
job_states() {
    scontrol -o show job "$1" 2>/dev/null | awk '{
        t = "-"; st = "?"; r = "-"
        for (i = 1; i <= NF; i++) {
            if ($i ~ /^ArrayTaskId=/) t = substr($i, 13)
            if ($i ~ /^JobState=/) st = substr($i, 10)
            if ($i ~ /^Reason=/) r = substr($i, 8)
        }
        print t, st, r
    }' | sort -n
}
terminal='COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|BOOT_FAIL|DEADLINE|PREEMPTED'
for m in "${MERGE[@]}"; do
    while :; do
        st="$(job_states "$m" | awk '{print $2}')"
        [[ "$st" =~ ^($terminal)$ ]] && break
        ours_alive "$S" slurmctld || fail "slurmctld exited while job $m was ${st:-unknown}"
        [[ $SECONDS -lt $deadline ]] || fail "merge job $m still ${st:-unknown} after ${TIMEOUT}s"
        sleep 0.5
    done
done
say "jobs done after $((SECONDS - START_S))s"

# check LABEL ARRAY_SPEC: every task and the merge COMPLETED, each slice K/N from its id, the
# merged metrics.json equal to the unsharded one.
check() {
    local label="$1" lo="${2%-*}" hi="${2#*-}" jid mid w="$S/work/$1" id n states
    jid="${ARRAY[$label]}"
    mid="${MERGE[$label]}"
    n=$((hi - lo + 1))
    states="$(job_states "$jid")"
    [[ "$(awk '$2 == "COMPLETED"' <<< "$states" | wc -l)" -eq "$n" ]] ||
        fail "--array=$2: not all $n tasks of job $jid COMPLETED (task state reason): $(paste -sd, <<< "$states")"
    [[ "$(job_states "$mid" | awk '{print $2}')" == COMPLETED ]] ||
        fail "--array=$2: merge job $mid: $(job_states "$mid" | cut -d' ' -f2-)"
    for id in $(seq "$lo" "$hi"); do
        [[ "$(cat "$w/slices/shard-$id/shard.txt")" == "$((id - lo + 1))/$n" ]] ||
            fail "--array=$2: task $id ran slice $(cat "$w/slices/shard-$id/shard.txt"), not $((id - lo + 1))/$n"
    done
    cmp "$w/merged/metrics.json" "$S/work/unsharded/metrics.json" ||
        fail "--array=$2: merged metrics.json differs from the unsharded run's"
    cmp "$w/merged/runs.jsonl" "$S/work/unsharded/runs.jsonl" ||
        fail "--array=$2: merged runs.jsonl differs from the unsharded run's"
    say "--array=$2: $n slices, merged metrics.json and runs.jsonl equal to the unsharded run's"
}
check a 1-4
check b 3-5
say "passed in $((SECONDS - START_S))s"
