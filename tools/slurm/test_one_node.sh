#!/usr/bin/env bash
# The Slurm example on a real Slurm: installs Slurm and MUNGE from Debian's packages, starts a
# one-node cluster on this machine (slurmctld and slurmd on localhost, no cgroups), submits
# tools/slurm/frames.sbatch as an array job of 4 tasks (IDs 3-6: they need not start at 0) and
# tools/slurm/gif.sbatch as a job depending on it, waits, and checks that every frame and both
# GIFs are byte-identical to a run on one machine. Everything lives in one temporary folder; the
# daemons are stopped by their process ids and the folder removed on the way out.
#
#   tools/slurm/test_one_node.sh [path/to/icefall]      (default: target/release/icefall)
#
# Needs root (to install the packages and run slurmd).
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
icefall=$(realpath "${1:-$repo/target/release/icefall}")
[[ -x $icefall ]] || { echo "test_one_node: no icefall binary at $icefall (cargo build --release)" >&2; exit 1; }

# --- Slurm and MUNGE from Debian ---------------------------------------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get -o DPkg::Lock::Timeout=600 update -qq
    apt-get -o DPkg::Lock::Timeout=600 install -y -qq slurm-wlm munge >/dev/null
fi

tmp=$(mktemp -d /tmp/icefall-slurm.XXXXXX)
chmod 755 "$tmp"
pids=()
jobs_submitted=()
cleanup() {
    status=$?
    set +e
    if ((${#jobs_submitted[@]})); then
        scancel "${jobs_submitted[@]}" 2>/dev/null
        for _ in $(seq 50); do
            [[ -z $(squeue -h -j "$(IFS=,; echo "${jobs_submitted[*]}")" 2>/dev/null) ]] && break
            sleep 0.2
        done
    fi
    if ((status != 0)); then
        for log in "$tmp"/log/*.log "$tmp"/run/*.log; do
            [[ -f $log ]] && { echo "--- $log (last lines)"; tail -n 25 "$log"; }
        done >&2
    fi
    # Stop the daemons by their ids, newest first.
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        kill "${pids[i]}" 2>/dev/null
    done
    for pid in "${pids[@]}"; do
        wait "$pid" 2>/dev/null
    done
    rm -rf "$tmp"
    exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- MUNGE, the authentication Slurm's daemons and commands use ---------------------------------
# The key is readable by munge alone; the socket's folder must be open to every user.
mkdir -p "$tmp/munge" "$tmp/socket" "$tmp/state" "$tmp/spool" "$tmp/log" "$tmp/run"
head -c 1024 /dev/urandom >"$tmp/munge/munge.key"
chmod 700 "$tmp/munge"
chmod 400 "$tmp/munge/munge.key"
chmod 755 "$tmp/socket"
chown -R munge:munge "$tmp/munge" "$tmp/socket"
socket=$tmp/socket/munge.socket
setpriv --reuid=munge --regid=munge --init-groups \
    munged --foreground --key-file="$tmp/munge/munge.key" --socket="$socket" \
    --pid-file="$tmp/munge/munged.pid" --seed-file="$tmp/munge/munged.seed" \
    >"$tmp/log/munged.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [[ -S $socket ]] && break; sleep 0.1; done
[[ -S $socket ]] || { echo "test_one_node: munged did not start" >&2; exit 1; }

# --- a one-node cluster ---------------------------------------------------------------------------
host=$(hostname -s)
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=icefalltest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i >"$tmp/log/slurmctld.stderr.log" 2>&1 &
pids+=($!)
slurmd -D -N "$host" >"$tmp/log/slurmd.stderr.log" 2>&1 &
pids+=($!)
for _ in $(seq 150); do
    sinfo -h -N -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
    sleep 0.2
done
sinfo -h -N -o '%T' | grep -qE '^(idle|mixed|allocated)' || { echo "test_one_node: the node never came up" >&2; exit 1; }

# --- the same small animation on one machine and as an array job --------------------------------
scene=$repo/tests/fixtures/blender/cube12_origin_world.dae
flags=(--frames 8 --fps 12 --size 32x24 --spp 2 --max-depth 6)
"$icefall" sim "$scene" "${flags[@]}" -q --out "$tmp/single" >/dev/null 2>&1

export ICEFALL=$icefall
cd "$tmp/run"
frames_job=$(sbatch --parsable --array=3-6 --cpus-per-task=1 "$repo/tools/slurm/frames.sbatch" \
    "$scene" "${flags[@]}" --out "$tmp/farm")
jobs_submitted+=("$frames_job")
gif_job=$(sbatch --parsable --dependency="afterany:$frames_job" "$repo/tools/slurm/gif.sbatch" \
    "$tmp/farm/frames" -o "$tmp/farm/joined.gif" --fps 12)
jobs_submitted+=("$gif_job")
echo "test_one_node: submitted array job $frames_job (tasks 3-6) and GIF job $gif_job"

deadline=$((SECONDS + 300))
while [[ -n $(squeue -h -j "$frames_job,$gif_job") ]]; do
    ((SECONDS < deadline)) || { echo "test_one_node: the jobs did not finish in 300 s" >&2; squeue >&2; exit 1; }
    sleep 1
done

# --- the checks -----------------------------------------------------------------------------------
fail=0
states=$({ scontrol -o show job "$frames_job"; scontrol -o show job "$gif_job"; } 2>/dev/null | grep -o 'JobState=[A-Z_]*' | sort | uniq -c)
[[ $(echo "$states" | grep -c COMPLETED) == 1 && $(echo "$states" | wc -l) == 1 ]] \
    || { echo "test_one_node: not every job completed: $states" >&2; fail=1; }
for task in 3 4 5 6; do
    log=$tmp/run/icefall-frames-${frames_job}_$task.log
    grep -q "^rendered 2 frame(s), kept 0" "$log" \
        || { echo "test_one_node: task $task did not render its 2 frames:" >&2; cat "$log" >&2; fail=1; }
done
for k in $(seq 1 8); do
    name=$(printf 'frame_%04d.png' "$k")
    cmp -s "$tmp/single/frames/$name" "$tmp/farm/frames/$name" \
        || { echo "test_one_node: $name differs from the single-machine run" >&2; fail=1; }
done
gif=cube12_origin_world.gif
cmp -s "$tmp/single/$gif" "$tmp/farm/$gif" \
    || { echo "test_one_node: the GIF the last task wrote differs" >&2; fail=1; }
cmp -s "$tmp/single/$gif" "$tmp/farm/joined.gif" \
    || { echo "test_one_node: the GIF of the dependent job differs" >&2; fail=1; }
leftovers=$(find "$tmp/farm" -name '*.partial-*' | wc -l)
((leftovers == 0)) || { echo "test_one_node: $leftovers temporary files left" >&2; fail=1; }
((fail == 0)) || exit 1
echo "test_one_node: jobs $(echo $states), tasks 3-6 rendered 2 frames each"
echo "test_one_node: 8 frames and 2 GIFs from 4 Slurm array tasks are byte-identical to one run: passed"
