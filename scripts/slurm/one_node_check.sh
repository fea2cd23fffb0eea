#!/usr/bin/env bash
# A one-node Slurm (Debian's slurm-wlm: apt-get install slurm-wlm) started in a temporary
# directory, both campaigns submitted through submit.sh, each compared byte for byte with the
# single run, then the daemons stopped. Needs root (slurmd), munge and free ports 6817/6818;
# not part of .ci/run (CI machines have no Slurm). Usage, from the repository root:
#   DRILLVISION=target/release/drillvision scripts/slurm/one_node_check.sh
set -euo pipefail
bin=${DRILLVISION:-target/release/drillvision}
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
budget=$PWD/data/budgets/paper.toml
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
mkdir -p "$tmp"/{state,spool,log}
node=$(hostname -s)
cpus=$(nproc)
cat > "$tmp/slurm.conf" <<CONF
ClusterName=dvcheck
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
NodeName=$node CPUs=$cpus State=UNKNOWN
PartitionName=check Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$tmp/slurm.conf DRILLVISION=$bin
pgrep -x munged >/dev/null || { mkdir -p /run/munge; chown munge:munge /run/munge 2>/dev/null || true; munged --force; }
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
stop() {
    kill "$(cat "$tmp/slurmd.pid" 2>/dev/null)" "$(cat "$tmp/slurmctld.pid" 2>/dev/null)" 2>/dev/null || true
    rm -rf "$tmp"
}
trap stop EXIT
for _ in $(seq 30); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 1; done
read -r _ bmerge < <("$here/submit.sh" budget "$budget" 100000 4 "$tmp/b" 3)
read -r _ dmerge < <("$here/submit.sh" detector "$budget" 4 2 "$tmp/d" 1)
for j in "$bmerge" "$dmerge"; do
    while squeue -h -j "$j" 2>/dev/null | grep -q .; do sleep 2; done
done
"$bin" budget "$budget" --trials 100000 --seed 3 --format json > "$tmp/b.single"
"$bin" budget "$budget" --detector-study 4 --seed 1 --format json > "$tmp/d.single"
cmp "$tmp/b.single" "$tmp/b/results.json"
cmp "$tmp/d.single" "$tmp/d/results.json"
test -s "$tmp/b/report/report.html"
echo "one-node Slurm: budget (4 array tasks) and detector study (2 array tasks) merged = single runs"
