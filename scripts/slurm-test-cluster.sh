#!/usr/bin/env bash
# A one-machine Slurm cluster (Debian's slurmctld + slurmd + munge, no
# systemd) for the sweep round trip (scripts/e2e-slurm.sh). Adapted from the
# project's checked recipe. Run as root.
#   scripts/slurm-test-cluster.sh up     start munge, slurmctld, slurmd; wait until idle
#   scripts/slurm-test-cluster.sh down   stop what `up` started
#   scripts/slurm-test-cluster.sh env    print `export SLURM_CONF=...` for other shells
# SLURM_DIR (default /tmp/roost-slurm) holds config, state, spool and logs;
# SLURM_SLOTS (default: all cores) sets the node's CPUs.
set -euo pipefail
# Daemons live in /usr/sbin, which a non-login PATH may lack.
export PATH="$PATH:/usr/sbin:/sbin"
D=${SLURM_DIR:-/tmp/roost-slurm}
export SLURM_CONF=$D/slurm.conf

up() {
  if ! command -v slurmctld >/dev/null; then
    echo "slurm-test-cluster: slurmctld not installed (scripts/ci-install.sh installs it as root)" >&2
    return 1
  fi
  [ "$(id -u)" -eq 0 ] || { echo "slurm-test-cluster: must run as root" >&2; return 1; }
  mkdir -p "$D"/{state,spool}
  # slurmctld must resolve its own short host name.
  H=$(hostname -s)
  getent hosts "$H" >/dev/null || echo "127.0.0.1 $H" >> /etc/hosts
  cat > "$SLURM_CONF" <<CONF
ClusterName=roost-ci
SlurmctldHost=$H
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1,sched_min_interval=0,batch_sched_delay=0
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
MaxArraySize=100001
MaxJobCount=200000
SlurmdParameters=config_overrides
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
NodeName=$H CPUs=${SLURM_SLOTS:-$(nproc)} State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
    chown munge:munge /etc/munge/munge.key
    chmod 400 /etc/munge/munge.key
  fi
  install -d -o munge -g munge -m 0755 /run/munge
  if ! { [ -S /run/munge/munge.socket.2 ] && munge -n >/dev/null 2>&1; }; then
    runuser -u munge -- /usr/sbin/munged
  fi
  # -i: ignore state from an earlier cluster in the same folder.
  /usr/sbin/slurmctld -i
  /usr/sbin/slurmd
  for _ in $(seq 1 200); do
    sinfo -h -o %T 2>/dev/null | grep -qx idle && return 0
    sleep 0.1
  done
  echo "slurm-test-cluster: slurm did not come up" >&2
  tail -n 20 "$D"/slurm*.log >&2 || true
  return 1
}

down() {
  local pids=()
  for f in "$D/slurmd.pid" "$D/slurmctld.pid" /run/munge/munged.pid; do
    if [ -s "$f" ]; then
      p=$(cat "$f")
      kill "$p" 2>/dev/null && pids+=("$p") || true
    fi
  done
  # Wait for the daemons to exit, so that their folders can be removed.
  for _ in $(seq 1 50); do
    alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ "$alive" -eq 0 ] && return 0
    sleep 0.1
  done
  echo "slurm-test-cluster: daemons still running after 5 s: ${pids[*]}" >&2
}

env() {
  echo "export SLURM_CONF=$SLURM_CONF"
}

"${1:-up}"
