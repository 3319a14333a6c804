#!/usr/bin/env bash
# A single-node Slurm cluster in one folder, for tests of rltui's Slurm studies (tests/slurm.rs).
#
#   scripts/slurm_cluster.sh up DIR      installs Slurm and MUNGE where missing (Debian, as root),
#                                        starts munged, slurmctld and slurmd with every file in
#                                        DIR, waits for the node, prints `SLURM_CONF=DIR/slurm.conf`
#   scripts/slurm_cluster.sh down DIR    cancels the jobs and stops the daemons of DIR
#
# The daemons talk on free loopback ports and through a MUNGE socket and key of their own, so the
# cluster neither needs nor disturbs a Slurm or MUNGE the machine already runs. Exit status 77
# means "cannot here" (not root, no apt-get, no packages), with the reason on stderr.
set -euo pipefail

cannot() { echo "slurm_cluster: $*" >&2; exit 77; }

# A Unix socket's path holds at most 108 bytes, and munged's (and slurmd's step sockets in its
# spool) live in DIR: a DIR deep in a user's home (a clone in a long path) is reached through a
# short link in /tmp instead, named after DIR, so `up` and `down` find the same one.
short() {
  local dir=$1
  if [ "${#dir}" -le 40 ]; then
    echo "$dir"
    return
  fi
  local link
  link="/tmp/rltui-slurm-$(printf %s "$dir" | cksum | cut -d' ' -f1)"
  ln -sfn "$dir" "$link"
  echo "$link"
}

up() {
  [ "$(id -u)" = 0 ] || cannot "needs root (slurmd starts jobs as their user)"
  mkdir -p "$1"
  local dir
  dir=$(short "$1")
  if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
      || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    command -v apt-get >/dev/null || cannot "Slurm is not installed and there is no apt-get to install it"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        slurmctld slurmd slurm-client munge) >"$dir/apt.log" 2>&1 \
      || cannot "apt-get could not install slurmctld slurmd slurm-client munge (see $dir/apt.log)"
  fi
  mkdir -p "$dir"/{munge,state,spool,log}
  chmod 700 "$dir/munge"
  head -c 1024 /dev/urandom >"$dir/munge/munge.key"
  chmod 400 "$dir/munge/munge.key"
  munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munged.seed" 2>>"$dir/log/munged.log" \
    || cannot "munged did not start (see $dir/log/munged.log)"
  local ports cpus host
  ports=$(python3 - <<'PY' 2>/dev/null || echo "$((20000 + RANDOM % 20000)) $((40000 + RANDOM % 20000))"
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))
PY
)
  cpus=$(nproc)
  host=$(hostname -s)
  cat >"$dir/slurm.conf" <<CONF
ClusterName=rltui
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=${ports% *}
SlurmdPort=${ports#* }
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire: how long a requeued job waits to start again (120 s by default; its old
# credential must have expired on the node, or the new start is refused as revoked).
AuthInfo=socket=$dir/munge/munge.socket,cred_expire=10
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=3600
KillWait=30
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=rltui Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF=$dir/slurm.conf
  slurmctld -c || cannot "slurmctld did not start (see $dir/log/slurmctld.log)"
  slurmd || cannot "slurmd did not start (see $dir/log/slurmd.log)"
  for _ in $(seq 1 120); do
    if sinfo -h -o %T 2>/dev/null | grep -qx idle; then
      echo "SLURM_CONF=$dir/slurm.conf"
      return 0
    fi
    sleep 0.5
  done
  cannot "the node did not come up in 60 s (see $dir/log/)"
}

down() {
  local dir
  dir=$(short "$1")
  export SLURM_CONF=$dir/slurm.conf
  scancel --full --user=root >/dev/null 2>&1 || true
  for _ in $(seq 1 20); do
    [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
    sleep 0.5
  done
  local pids=()
  for pid_file in slurmd.pid slurmctld.pid munge/munged.pid; do
    if [ -f "$dir/$pid_file" ]; then
      pids+=("$(cat "$dir/$pid_file")")
      kill "${pids[-1]}" 2>/dev/null || true
    fi
  done
  # slurmctld saves its state before it exits; wait for the daemons to be gone.
  for _ in $(seq 1 40); do
    local alive=0
    for pid in "${pids[@]}"; do
      if kill -0 "$pid" 2>/dev/null && ! grep -q '^State:.*Z' "/proc/$pid/status" 2>/dev/null; then
        alive=1
      fi
    done
    [ "$alive" = 0 ] && break
    sleep 0.25
  done
  # The jobs' steps outlive slurmd; scancel has asked them to end, give them a moment.
  for _ in $(seq 1 20); do
    pgrep -f '^slurmstepd' >/dev/null || break
    sleep 0.5
  done
}

case "${1:-}" in
  up) up "$2" ;;
  down) down "$2" ;;
  *) echo "usage: $0 up|down DIR" >&2; exit 2 ;;
esac
