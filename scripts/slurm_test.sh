#!/usr/bin/env bash
# A real Slurm cluster on this machine, and gearscan's job-array script on it
# (issue 15, part 4). Installs Debian's Slurm and MUNGE packages when missing
# (apt-get, as root), starts munged, slurmctld and slurmd on localhost from a
# minimal slurm.conf in a temporary directory (one node, `nproc` CPUs, one
# partition; no cgroups, no systemd, no accounting daemon), then:
#
#   1. submits scripts/slurm_scan.sh as a 4-task job array on a small sweep
#      map (8 lines per shard with AVX2, 16 with AVX-512, in two waves),
#      checks that every task COMPLETED, that the directory holds exactly the
#      tables of one unsharded run (scripts/compare_tables.py) and that
#      `gearscan status --verify` passes;
#   2. the fault case: the same array into a fresh directory, one task
#      scancel'led once it has finished its first wave of chunks; checks
#      that the others completed, that `gearscan status` reports that shard
#      unfinished, resubmits that one task (`sbatch --array=K`, which resumes)
#      and checks again: the tables of one unsharded run, nothing lost,
#      nothing twice, `status --verify` passes.
#
# The daemons are stopped and the temporary directory removed however the
# script ends (KEEP=1 keeps the directory for a look). Not root, no apt-get,
# no binary: it fails, loudly; it never skips. About a minute on two cores
# once the packages are there (their install adds 10–40 s).
#
#   scripts/slurm_test.sh            # uses target/release/gearscan (GEARSCAN=… for another)
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

say() { printf 'slurm_test: %s\n' "$*"; }
die() {
    printf 'slurm_test: FAIL: %s\n' "$*" >&2
    exit 1
}
t0=$EPOCHREALTIME
since() { awk -v a="$1" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }'; }
timings=()
lap() { # lap NAME START: record how long NAME took
    timings+=("$(printf '%-34s %6s s' "$1" "$(since "$2")")")
}

[ "$(id -u)" -eq 0 ] || die "must run as root: it installs Debian packages and runs slurmd, which runs the jobs, as root"
bin=${GEARSCAN:-$repo/target/release/gearscan}
[ -x "$bin" ] || die "no gearscan binary at $bin (cargo build --release --locked, or set GEARSCAN)"
bin=$(realpath "$bin")

work=""        # the temporary directory: slurm.conf, state, logs, scans
made_policy="" # this script's /usr/sbin/policy-rc.d, while it installs
pids=()        # the daemons, in start order
cleanup() {
    local rc=$? pid i
    set +e
    trap - INT TERM
    if [ -n "${SLURM_CONF:-}" ] && [ ${#pids[@]} -ge 2 ]; then
        # Jobs still queued or running (a failure mid-test) go first, so
        # that no job step outlives the daemons.
        scancel --quiet --user=root 2>/dev/null
        for _ in $(seq 1 60); do
            [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
            sleep 0.5
        done
    fi
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        pid=${pids[i]}
        kill -TERM "$pid" 2>/dev/null || continue
        for _ in $(seq 1 40); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.25
        done
        kill -KILL "$pid" 2>/dev/null
        wait "$pid" 2>/dev/null
    done
    if [ "$rc" -ne 0 ]; then
        for f in ${work:+"$work"/log/*}; do
            [ -f "$f" ] || continue
            printf '\n--- %s (last 25 lines)\n' "${f#"$work"/}" >&2
            tail -n 25 "$f" >&2
        done
    fi
    [ -n "$made_policy" ] && rm -f /usr/sbin/policy-rc.d
    if [ -n "$work" ] && [ -n "${KEEP:-}" ]; then
        say "kept $work"
    elif [ -n "$work" ]; then
        rm -rf "$work"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# -- packages ----------------------------------------------------------------
t=$EPOCHREALTIME
missing=()
for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    command -v apt-get >/dev/null || die "no apt-get: install ${missing[*]} by hand (Debian/Ubuntu packages)"
    say "installing ${missing[*]} (apt-get)"
    # The packages' maintainer scripts would start the system's munge,
    # slurmctld and slurmd (without a slurm.conf); this test starts its own.
    # A policy-rc.d that forbids starts, only if there is none, only for the
    # install.
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\n# slurm_test.sh: no service starts during its apt-get install\nexit 101\n' \
            >/usr/sbin/policy-rc.d
        chmod 755 /usr/sbin/policy-rc.d
        made_policy=1
    fi
    apt_log=$(mktemp)
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
        apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >"$apt_log" 2>&1; then
        cat "$apt_log" >&2
        rm -f "$apt_log"
        die "apt-get could not install ${missing[*]}"
    fi
    rm -f "$apt_log"
    if [ -n "$made_policy" ]; then
        rm -f /usr/sbin/policy-rc.d
        made_policy=""
    fi
fi
for c in mungekey munged slurmctld slurmd sbatch sinfo squeue scontrol scancel; do
    command -v "$c" >/dev/null || die "$c not found after installing slurm-wlm and munge"
done
if [ ${#missing[@]} -gt 0 ]; then
    lap "packages (installed ${missing[*]})" "$t"
else
    lap "packages (already installed)" "$t"
fi
if ! python3 -c 'import pandas, pyarrow' 2>/dev/null; then
    say "pandas/pyarrow missing for scripts/compare_tables.py: running scripts/setup.sh"
    scripts/setup.sh
fi

# -- the cluster -------------------------------------------------------------
work=$(mktemp -d /tmp/gearscan-slurm.XXXXXX)

t=$EPOCHREALTIME
# munged insists that everyone may traverse to its socket and that no one
# else may write where its key and logs are.
chmod 755 "$work"
mkdir -p "$work"/{munge,state,spool,log,scans}
chmod 711 "$work/munge"
mungekey --create --keyfile="$work/munge/munge.key"
munged --foreground --socket="$work/munge/munge.sock" --key-file="$work/munge/munge.key" \
    --pid-file="$work/munge/munged.pid" --seed-file="$work/munge/munged.seed" \
    --log-file="$work/log/munged.log" 2>/dev/null &
pids+=($!)
for _ in $(seq 1 40); do
    [ -S "$work/munge/munge.sock" ] && break
    sleep 0.25
done
[ -S "$work/munge/munge.sock" ] || die "munged did not start"

host=$(hostname -s)
cpus=$(nproc)
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s:
    x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<EOF
# A one-node cluster on localhost for scripts/slurm_test.sh.
ClusterName=gearscantest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge/munge.sock
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
MailProg=/bin/true
# No cgroups in a container: processes tracked by their parents, no task binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SlurmdParameters=config_overrides
# Whole CPUs as the consumable, so that 1-CPU tasks share the node.
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
MpiDefault=none
SwitchType=switch/none
# No slurmdbd: no sacct. Finished jobs stay in scontrol for MinJobAge
# seconds, and every finished task is written to JobCompLoc.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$work/log/jobcomp.txt
MinJobAge=3600
KillWait=10
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -f "$SLURM_CONF" >"$work/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N "$host" -f "$SLURM_CONF" >"$work/log/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 1 120); do
    state=$(sinfo -h -N -n "$host" -o %t 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.5
done
[ "$state" = idle ] || die "node $host is not idle after 60 s (sinfo: ${state:-no answer})"
lap "cluster up ($host, $cpus CPUs)" "$t"
say "cluster up: node $host idle, $cpus CPUs, slurmctld :$ctld_port, slurmd :$slurmd_port"

# -- the scenario and its unsharded run -------------------------------------
# A shard on one thread runs its chunks (one sweep line each, two chains: up
# and down) in waves of 2 · lane-width chains (src/jobs/scan.rs), i.e.
# lane-width lines. Two waves per shard, so that a shard can be cancelled
# between them below: 4 shards · 2 waves · lane-width lines of 21 ω each way
# (32 lines with AVX2, 64 with AVX-512). The lane width is read from the
# metadata of a four-case probe run.
"$bin" scan --preset default --omega 0.7:0.71:2 --values 0.171 --line f_p --lyapunov off \
    --refine off --threads 1 --quiet --out "$work/scans/probe" >/dev/null
width=$(python3 -c 'import glob, sys, pyarrow.parquet as pq
print(pq.read_metadata(glob.glob(sys.argv[1] + "/cases/*.parquet")[0]).metadata[b"gearscan.lane_width"].decode())' \
    "$work/scans/probe")
shards=4
lines=$((shards * 2 * width))
scenario="$work/scenario.toml"
"$bin" presets default | sed \
    -e 's/^name = .*/name = "slurm-test"/' \
    -e 's/^omega = "0.6:1:401"/omega = "0.7:0.9:21"/' \
    -e "s/^values = .*/values = \"0.141:0.211:$lines\"/" \
    -e 's/^refine = .*/refine = 0.002/' >"$scenario"
if ! grep -q '^omega = "0.7:0.9:21"' "$scenario" || ! grep -q "^values = \"0.141:0.211:$lines\"" "$scenario"; then
    die "the default preset changed its layout: edit the sed lines of $0"
fi
chunks=$("$bin" scan "$scenario" --dry-run --out "$work/scans/dry" | sed -n 's/.* in \([0-9]*\) chunks$/\1/p')
[ "$chunks" = "$lines" ] || die "expected $lines chunks, one a line; the dry run says ${chunks:-nothing}"
per_shard=$((chunks / shards))

t=$EPOCHREALTIME
ref="$work/scans/unsharded"
"$bin" scan "$scenario" --out "$ref" --quiet >"$work/log/unsharded.log" 2>&1 \
    || die "the unsharded run failed: $(tail -n 3 "$work/log/unsharded.log")"
lap "unsharded run ($chunks lines, all CPUs)" "$t"

# -- helpers -----------------------------------------------------------------
export GEARSCAN="$bin"
submit() { # submit OUT_DIR ARRAY: sbatch slurm_scan.sh as an array, print the job id
    local id
    id=$(sbatch --parsable --array="$2" --cpus-per-task=1 --chdir="$work" \
        --output="$work/log/task-%A_%a.log" \
        "$repo/scripts/slurm_scan.sh" "$scenario" "$1") || return 1
    echo "${id%%;*}"
}
# `sbatch --wait` polls at 2, 4, 8, 16, then 32 s: up to half a minute late
# for each array of this test. Polled here every half second instead.
wait_job() { # wait_job JOB: until every task of the array has ended
    local _
    for _ in $(seq 1 1200); do
        states "$1" | awk '$2 ~ /^(PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED|REQUEUED|RESIZING|SIGNALING|STAGE_OUT)$/ { busy = 1 }
            END { exit busy ? 0 : 1 }' || return 0
        sleep 0.5
    done
    die "job $1 still running after 10 minutes: $(states "$1")"
}
states() { # states JOB: one line "TASK STATE EXITCODE" per array task (none if unknown)
    { scontrol -o show job "$1" 2>/dev/null || true; } | awk '{
        delete v
        for (i = 1; i <= NF; i++) { k = index($i, "="); if (k) v[substr($i, 1, k - 1)] = substr($i, k + 1) }
        print v["ArrayTaskId"], v["JobState"], v["ExitCode"]
    }' | sort -n
}
expect_states() { # expect_states JOB "0 COMPLETED" "1 CANCELLED" …
    local job=$1 got want
    shift
    got=$(states "$job" | awk '{ print $1, $2 }')
    want=$(printf '%s\n' "$@")
    [ "$got" = "$want" ] || die "job $job: tasks ended as
$(states "$job")
expected
$want"
}
finished_of() { # finished_of DIR K: chunks of shard K/4 that `gearscan status` counts finished
    "$bin" status "$1" | sed -n "s|^  shard $2/$shards: \([0-9]*\) of [0-9]* chunks finished.*|\1|p"
}
check_dir() { # check_dir DIR WHAT: the tables of the unsharded run, verified, no temporaries left
    local d=$1 st
    python3 scripts/compare_tables.py "$ref" "$d" --tables cases strobe jumps windows \
        >"$work/log/compare-$2.txt" 2>&1 \
        || die "$2: the tables differ from the unsharded run: $(cat "$work/log/compare-$2.txt")"
    st=$("$bin" status "$d" --verify 2>&1) || die "$2: gearscan status --verify failed: $st"
    grep -q "finished: $chunks of $chunks chunks (100.0%): complete" <<<"$st" \
        || die "$2: status does not say complete: $st"
    [ -z "$(find "$d" -name '*.tmp')" ] || die "$2: temporaries left: $(find "$d" -name '*.tmp')"
    say "$2: $(tr '\n' ';' <"$work/log/compare-$2.txt" | sed 's/;$//; s/;/, /g')"
}
no_errors() { # no_errors JOB [TASK]: no task's log (but TASK's) says error, warning or damaged
    local f bad=""
    for f in "$work"/log/task-"$1"_*.log; do
        [ "$f" = "$work/log/task-$1_${2:-}.log" ] && continue
        if grep -qiE 'error|warning|damaged|panick' "$f"; then
            bad+=$'\n'"${f##*/}: $(grep -iE 'error|warning|damaged|panick' "$f")"
        fi
    done
    [ -z "$bad" ] || die "job $1: its tasks' logs report problems:$bad"
}

# -- 1. the job array --------------------------------------------------------
t=$EPOCHREALTIME
array="$work/scans/array"
job=$(submit "$array" "0-$((shards - 1))")
wait_job "$job"
expect_states "$job" "0 COMPLETED" "1 COMPLETED" "2 COMPLETED" "3 COMPLETED"
no_errors "$job"
for k in $(seq 0 $((shards - 1))); do
    grep -q "chunks: $per_shard written now, .* (this was shard $k/$shards)" "$work/log/task-${job}_$k.log" \
        || die "task $k did not write its $per_shard chunks: $(cat "$work/log/task-${job}_$k.log")"
done
lap "job array, 4 tasks on $cpus CPUs" "$t"
check_dir "$array" "job array"

# -- 2. the fault case: one task cancelled mid-run, then resubmitted ----------
t=$EPOCHREALTIME
fault="$work/scans/fault"
victim=1
job=$(submit "$fault" "0-$((shards - 1))")
# Cancel the task once it is running and has written its first wave (its
# manifest exists): it then has finished chunks and chunks in flight.
manifest="$fault/manifest-shard-$(printf %03d $victim)-of-$(printf %03d $shards).json"
for _ in $(seq 1 1200); do
    [ -e "$manifest" ] && break
    sleep 0.05
done
[ -e "$manifest" ] || die "task $victim wrote no manifest within 60 s"
scancel "${job}_$victim"
t_cancel=$EPOCHREALTIME
wait_job "$job"
expect_states "$job" "0 COMPLETED" "1 CANCELLED" "2 COMPLETED" "3 COMPLETED"
lap "array with task $victim cancelled" "$t"
done_before=$(finished_of "$fault" $victim)
[ -n "$done_before" ] || die "status names no shard $victim/$shards: $("$bin" status "$fault")"
[ "$done_before" -lt "$per_shard" ] \
    || die "task $victim finished all its chunks before the cancel: no fault happened (a slower scenario is needed)"
status_out=$("$bin" status "$fault" 2>&1) || die "status of the cancelled run failed: $status_out"
grep -q '): complete' <<<"$(grep '^finished:' <<<"$status_out")" \
    && die "status calls the run complete with shard $victim cancelled: $status_out"
say "task $victim cancelled $(awk -v a="$t_cancel" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }') s before the array ended, with $done_before of its $per_shard chunks finished; status: $(grep '^finished:' <<<"$status_out")"
say "its log: $(tr '\n' ' ' <"$work/log/task-${job}_$victim.log")"
say "temporaries it left: $(find "$fault" -name '*.tmp' | wc -l) (a stop by SIGTERM discards the chunks in flight; the resume removes any)"
no_errors "$job" "$victim"

t=$EPOCHREALTIME
# A single resubmitted task is an array of one: Slurm sets its
# SLURM_ARRAY_TASK_COUNT to 1, so the shard count is given explicitly.
again=$(GEARSCAN_SHARDS=$shards submit "$fault" "$victim")
wait_job "$again"
expect_states "$again" "$victim COMPLETED"
no_errors "$again"
log="$work/log/task-${again}_$victim.log"
written=$(sed -n "s/^chunks: \([0-9]*\) written now, .*/\1/p" "$log")
[ "$written" = $((per_shard - done_before)) ] \
    || die "the resubmitted task wrote ${written:-no} chunks, expected $((per_shard - done_before)) ($per_shard less the $done_before it had): $(cat "$log")"
lap "resubmitted task $victim (resume)" "$t"
check_dir "$fault" "cancelled and resumed"
say "resubmitted task $victim: $written chunks written now, the $done_before finished ones skipped"

timings+=("$(printf '%-34s %6s s' total "$(since "$t0")")")
say "timings:"
printf '  %s\n' "${timings[@]}"
echo "slurm_test: 2 passed, 0 failed"
