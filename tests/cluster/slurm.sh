#!/usr/bin/env bash
# Opt-in end-to-end test of the Slurm recipe on a real single-node Slurm:
# starts munged, slurmctld and slurmd on localhost (private sockets, ports,
# spool and state under a scratch directory), submits a 4-task job array of
# sample ranges and a merge job with --dependency=afterok through
# scripts/slurm/submit.sh, waits, and compares the merged EXR bit for bit with
# a single `rendeq render`. Needs root and Debian's slurm-wlm and munge
# (installed with apt-get if missing). Run after `cargo build --release`:
#
#   bash tests/cluster/slurm.sh
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
rendeq=${RENDEQ:-$repo/target/release/rendeq}
[[ -x "$rendeq" ]] || { echo "no $rendeq: run cargo build --release first" >&2; exit 1; }
[[ $(id -u) == 0 ]] || { echo "needs root (slurmd runs jobs as their user)" >&2; exit 1; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get install -y slurm-wlm munge
fi

work=$(mktemp -d /tmp/rendeq-slurm.XXXXXX)
chmod 755 "$work"
stop() {
    for pid in "$work"/slurmd.pid "$work"/slurmctld.pid "$work"/munge-run/munged.pid; do
        [[ -f "$pid" ]] && kill "$(cat "$pid")" 2>/dev/null || true
    done
}
trap stop EXIT

# munge: its own key and files (private), socket (readable by all), run as
# the munge user
mkdir -p "$work/munge" "$work/munge-run"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$work/munge"
chmod 755 "$work/munge-run"
chmod 400 "$work/munge/munge.key"
chown -R munge:munge "$work/munge" "$work/munge-run"
su -s /bin/sh munge -c "munged --socket=$work/munge-run/munge.sock \
    --key-file=$work/munge/munge.key --pid-file=$work/munge-run/munged.pid \
    --log-file=$work/munge/munged.log --seed-file=$work/munge/munged.seed"

host=$(hostname -s)
port=$(( 20000 + RANDOM % 20000 ))
mkdir -p "$work/state" "$work/spool" "$work/out"
cat > "$work/slurm.conf" <<CONF
ClusterName=rendeqtest
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$(( port + 1 ))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge-run/munge.sock
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
    sinfo -h -o %T 2>/dev/null | grep -q idle && break
    sleep 1
done
sinfo

scene=$repo/scenes/cornell.toml
spp=42 # 4 parts of 10, 11, 10 and 11 samples
flags="--resolution 48x40 --layers"
ids=$(RENDEQ="$rendeq" RENDER_FLAGS="$flags" CHECKPOINT_EVERY=1s \
    "$repo/scripts/slurm/submit.sh" "$scene" "$spp" 4 "$work/out")
echo "submitted array and merge: $ids"
for _ in $(seq 300); do
    [[ -z $(squeue -h -o %i) ]] && break
    sleep 1
done
[[ -z $(squeue -h -o %i) ]] || { squeue; echo "FAIL: jobs still queued after 300 s" >&2; exit 1; }
for log in "$work"/out/part-*.log "$work/out/merge.log"; do
    echo "--- $(basename "$log")"
    cat "$log"
done
"$rendeq" merge --status "$work"/out/part-*.state
[[ -f "$work/out/merged.exr" ]] || { echo "FAIL: the merge job wrote no merged.exr" >&2; exit 1; }

# shellcheck disable=SC2086
"$rendeq" render "$scene" --spp "$spp" $flags -o "$work/single.exr" 2>/dev/null
# the same image: the same pixels and provenance, but for the command line
contents() { "$rendeq" info "$1" | sed 1d | grep -v '^  command '; }
if [[ "$(contents "$work/single.exr")" == "$(contents "$work/out/merged.exr")" ]]; then
    echo "PASS: the merge of the 4-task Slurm array equals a single render bit for bit" \
        "($(contents "$work/single.exr" | head -1))"
    stop
    trap - EXIT
    # slurmctld writes its state as it shuts down: wait for the daemons to
    # exit before removing their directory (a cleanup failure is not a FAIL)
    for _ in $(seq 50); do
        pgrep -f "$work" >/dev/null || break
        sleep 0.2
    done
    rm -rf "$work" || echo "note: could not remove $work" >&2
else
    echo "FAIL: merged.exr differs from the single render (files kept in $work)" >&2
    exit 1
fi
