#!/usr/bin/env bash
# A real SLURM cluster on this machine, for tests/tests/slurm.rs: munged, one slurmctld on a
# bridge's address, and one slurmd per node, each node a network namespace with its own
# address (shared/reference/SLURM.md has why each setting is there).
#
#   tests/slurm-cluster.sh up DIR NODES [CPUS]   start it (CPUS a node, 1 by default)
#   tests/slurm-cluster.sh down DIR        stop what `up` started and delete its namespaces
#
# Nodes are n1…nNODES at 10.202.0.11…, the controller at 10.202.0.1 on the bridge. DIR
# holds the config, state, spool and logs. Everything stays on this machine.
set -euo pipefail
what=$1
dir=$(mkdir -p "$2" && cd "$2" && pwd)
net=10.202.0
bridge=dlslurm0

down() {
    # By the PIDs `up` wrote: slurmd first, so that nothing asks a stopped controller.
    for name in slurmd-n* slurmctld munged; do
        for pidfile in "$dir"/run/$name.pid; do
            [[ -f $pidfile ]] || continue
            kill "$(cat "$pidfile")" 2>/dev/null || true
        done
    done
    # The job steps a killed slurmd leaves behind (slurmstepd and what it started).
    pkill -f "slurmstepd.*$dir" 2>/dev/null || true
    for _ in $(seq 50); do
        alive=0
        for pidfile in "$dir"/run/*.pid; do
            [[ -f $pidfile ]] && kill -0 "$(cat "$pidfile")" 2>/dev/null && alive=1
        done
        ((alive)) || break
        sleep 0.1
    done
    for pidfile in "$dir"/run/*.pid; do
        [[ -f $pidfile ]] && kill -9 "$(cat "$pidfile")" 2>/dev/null || true
        rm -f "$pidfile"
    done
    for ns in $(ip netns list | awk '/^dlslurm-n/ {print $1}'); do
        # Whatever a job left running in the namespace goes with it.
        for p in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$p" 2>/dev/null || true; done
        ip netns del "$ns" 2>/dev/null || true
    done
    ip link del "$bridge" 2>/dev/null || true
}

if [[ $what == down ]]; then
    down
    exit 0
fi
[[ $what == up ]] || { echo "usage: $0 up DIR NODES | down DIR" >&2; exit 2; }
nodes=$3
cpus=${4:-1}
for program in munged slurmctld slurmd sbatch ip; do
    command -v "$program" >/dev/null || { echo "slurm-cluster: $program is not installed (apt-get install slurmctld slurmd slurm-client munge)" >&2; exit 1; }
done
[[ $(id -u) == 0 ]] || { echo "slurm-cluster: needs root (namespaces, and SLURM's daemons as SlurmUser=root)" >&2; exit 1; }
down
mkdir -p "$dir"/{run,log,state,spool,munge}

# munged of our own, on its own socket (slurm.conf's AuthInfo names it for every client).
munged --force --socket="$dir/munge/socket" --pid-file="$dir/run/munged.pid" \
    --log-file="$dir/log/munged.log" --seed-file="$dir/munge/seed" 2>>"$dir/log/munged.err"

ip link add "$bridge" type bridge
ip addr add "$net.1/24" dev "$bridge"
ip link set "$bridge" up
node_lines=
for i in $(seq "$nodes"); do
    ns=dlslurm-n$i
    ip netns add "$ns"
    ip -n "$ns" link set lo up
    ip link add "dlsl$i" type veth peer name eth0 netns "$ns"
    ip link set "dlsl$i" master "$bridge" up
    ip -n "$ns" addr add "$net.$((10 + i))/24" dev eth0
    ip -n "$ns" link set eth0 up
    node_lines+="NodeName=n$i NodeAddr=$net.$((10 + i)) CPUs=$cpus State=UNKNOWN"$'\n'
done

cat >"$dir/slurm.conf" <<EOF
ClusterName=dirloco-test
SlurmctldHost=$(hostname -s)($net.1)
AuthType=auth/munge
CredType=cred/munge
# A requeued job waits cred_expire seconds before it may start again (120 by default).
AuthInfo=socket=$dir/munge/socket,cred_expire=5
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool/%n
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd-%n.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd-%n.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
# Quick enough for a test: a pending job is looked at every second, a killed one's
# processes get 5 s between SIGTERM and SIGKILL.
SchedulerParameters=sched_interval=1
KillWait=5
MinJobAge=300
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
$node_lines
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
cat >"$dir/cgroup.conf" <<EOF
CgroupPlugin=cgroup/v1
CgroupAutomount=no
EOF

export SLURM_CONF=$dir/slurm.conf
slurmctld -f "$SLURM_CONF" -i
for i in $(seq "$nodes"); do
    ip netns exec "dlslurm-n$i" slurmd -f "$SLURM_CONF" -N "n$i"
done
echo "SLURM_CONF=$SLURM_CONF" >"$dir/env"
# Up when every node is idle.
for _ in $(seq 300); do
    idle=$(sinfo -h -N -o '%N %T' 2>/dev/null | awk '$2 == "idle"' | wc -l)
    ((idle == nodes)) && exit 0
    sleep 0.1
done
echo "slurm-cluster: the nodes did not come up in 30 s:" >&2
sinfo -N 2>&1 >&2 || true
tail -n 20 "$dir"/log/*.log >&2
exit 1
