#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine: installs Debian's slurmctld, slurmd,
# slurm-client and munge when missing, starts munged, slurmctld and slurmd with a configuration
# of their own, submits a planned whitted job with scripts/slurm/submit.sh, waits, and checks the
# merged image against a single-process render, byte for byte. Stops the daemons it started by
# their PIDs and removes what it wrote. Needs root (CI runs as root) and the release binary.
# Usage: tests/slurm/cluster_test.sh [path/to/whitted]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
whitted="$(realpath "${1:-$root/target/release/whitted}")"
say() { echo "slurm test: $*" >&2; }
fail() { say "FAILED: $*"; exit 1; }

[ -x "$whitted" ] || fail "no whitted binary at $whitted (build with cargo build --release)"
[ "$(id -u)" -eq 0 ] || fail "needs root to start munged and the Slurm daemons"

need=()
for cmd in slurmctld slurmd sbatch munged; do
  command -v "$cmd" >/dev/null || need+=("$cmd")
done
if [ "${#need[@]}" -gt 0 ]; then
  say "installing slurmctld slurmd slurm-client munge"
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      slurmctld slurmd slurm-client munge >/dev/null; } ||
    fail "Slurm and munge cannot be installed here (apt-get failed)"
fi
for cmd in slurmctld slurmd sbatch squeue sinfo scontrol munged; do
  command -v "$cmd" >/dev/null || fail "$cmd is still missing after installing Slurm"
done

work="$(mktemp -d /tmp/whitted-slurm.XXXXXX)"
chmod 755 "$work"
pids=()
cleanup() {
  local status=$?
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "$status" -ne 0 ]; then
    for log in "$work"/*.log; do [ -f "$log" ] && { say "--- $log"; tail -n 20 "$log" >&2; }; done
  fi
  rm -rf "$work"
  [ -n "${made_run_munge:-}" ] && rm -rf /run/munge
  exit "$status"
}
trap cleanup EXIT INT TERM

# munge: its key comes with the package; the socket goes where clients look for it.
[ -f /etc/munge/munge.key ] || fail "/etc/munge/munge.key is missing"
[ -d /run/munge ] || made_run_munge=1
mkdir -p /run/munge && chown munge:munge /run/munge && chmod 755 /run/munge
[ -d /var/lib/munge ] && chown munge:munge /var/lib/munge
[ -d /var/log/munge ] && chown munge:munge /var/log/munge
setpriv --reuid munge --regid munge --init-groups \
  munged --foreground --pid-file="$work/munged.pid" --log-file="$work/munged.log" >/dev/null 2>&1 &
pids+=("$!")
for _ in $(seq 50); do [ -S /run/munge/munge.socket.2 ] && break; sleep 0.1; done
[ -S /run/munge/munge.socket.2 ] || fail "munged did not start"

cpus="$(nproc)"
mkdir -p "$work/state" "$work/spool"
cat >"$work/slurm.conf" <<EOF
ClusterName=whitted-ci
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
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
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
NodeName=localhost CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
slurmctld -D -c -f "$SLURM_CONF" >/dev/null 2>&1 &
pids+=("$!")
slurmd -D -N localhost -f "$SLURM_CONF" >/dev/null 2>&1 &
pids+=("$!")

state=""
for _ in $(seq 120); do
  state="$(sinfo -h -n localhost -o %T 2>/dev/null | head -n1 || true)"
  case "$state" in
    idle) break ;;
    down* | drain*) scontrol update nodename=localhost state=resume >/dev/null 2>&1 || true ;;
  esac
  sleep 0.5
done
[ "$state" = idle ] || fail "the node never became idle (state '$state')"
say "cluster up: $(sinfo -h -o '%P %D %T %c')"

job="$work/job"
scene="$root/scenes/showcase.toml"
settings=(--width 120 --height 80 --samples 4)
"$whitted" plan "$scene" -o "$job" --tiles 3x2 --image "$work/merged.png" "${settings[@]}" -q >/dev/null
cd "$work"
ids="$(WHITTED="$whitted" "$root/scripts/slurm/submit.sh" "$job")"
read -r array merge <<<"$ids"
say "submitted render array $array and merge $merge"
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] || fail "the jobs did not finish in 5 minutes"

# Check the result, not only exit codes: a cancelled dependency still ends quietly.
"$whitted" status "$job" >"$work/status.log" || fail "tasks missing: $(cat "$work/status.log")"
[ -f "$work/merged.png" ] || fail "the merge job wrote no image ($(cat "$work"/whitted-merge-*.out 2>/dev/null))"
"$whitted" render "$scene" -o "$work/single.png" "${settings[@]}" -q
cmp "$work/merged.png" "$work/single.png" || fail "the merged image differs from a single render"
say "PASS: 6 tasks on Slurm merged into the single render, byte for byte"

# Pre-emption: a render requeued mid-way (Slurm sends it SIGTERM) keeps its checkpoint, and the
# requeued run, with --resume, writes the single render's image byte for byte.
long=(--width 240 --height 160 --samples 400)
cat >"$work/long.sbatch" <<EOF
#!/bin/bash
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=$work/long.out
"$whitted" render "$scene" -o "$work/long.png" ${long[*]} --resume -q
EOF
jid="$(sbatch --parsable "$work/long.sbatch")" || fail "sbatch of the long render failed"
for _ in $(seq 1200); do
  compgen -G "$work/long.png.partial/*.exr" >/dev/null && break
  sleep 0.1
done
compgen -G "$work/long.png.partial/*.exr" >/dev/null || fail "the long render wrote no checkpoint"
scontrol requeue "$jid" || fail "scontrol requeue $jid failed"
say "requeued $jid with $(ls "$work/long.png.partial" | wc -l) rows of tiles in its checkpoint"
# (Slurm makes a requeued job wait about two minutes before it is eligible again.)
for _ in $(seq 1200); do
  [ -z "$(squeue -h -j "$jid" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$jid" 2>/dev/null)" ] || fail "the requeued render did not finish in 10 minutes"
[ -f "$work/long.png" ] || fail "the requeued render wrote no image ($(cat "$work/long.out" 2>/dev/null))"
[ ! -e "$work/long.png.partial" ] || fail "the checkpoint outlived the finished image"
"$whitted" render "$scene" -o "$work/long-single.png" "${long[@]}" -q
cmp "$work/long.png" "$work/long-single.png" || fail "the resumed image differs from a single render"
say "PASS: a render requeued mid-way resumed from its checkpoint to the single render, byte for byte"
