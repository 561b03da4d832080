#!/usr/bin/env bash
# One dirloco experiment as one SLURM job: the coordinator on the allocation's first node, and
# one `worker serve` per node (that one included) started by srun, all connecting to it.
#
#   sbatch [SBATCH OPTIONS] dirloco.sbatch [OPTIONS] COORDINATOR COMMAND ARGS...
#
# COORDINATOR is the coordinator program (a path, or a name on PATH); COMMAND is run, suite,
# evolve or relearn with its usual arguments, among them --out FOLDER on a file system every
# node sees. The script adds --listen and --local-workers 0 itself.
#
# Options (before COORDINATOR):
#   --worker PATH          the worker program (default: `worker` beside COORDINATOR, else on PATH)
#   --slots N              simulations per worker (default: the CPUs SLURM gives its node)
#   --no-worker-here       no worker on the coordinator's node
#   --address ADDR         where the other nodes reach the coordinator (default: its node's
#                          NodeAddr, from `scontrol show node`)
#   --tls CONFIG           listen on tls/ instead of tcp/; the workers read CONFIG (a Zenoh
#                          config such as deploy/worker-tls.json5); give the coordinator its
#                          own --zenoh-config among ARGS
#   --no-requeue           at the time limit's signal, stop without requeueing the job
#
# The port is any free one (--listen tcp/0.0.0.0:0): two jobs on one node never share it. The
# coordinator writes it to FOLDER/listening, this script the address workers connect to to
# FOLDER/connect, which `workers.sbatch FOLDER` reads to add nodes to the running job.
#
# Time limits: --signal=B:TERM@300 sends SIGTERM to this script 300 s before the limit. It
# passes it to the coordinator, which finishes the batches in flight and stops (exit 130);
# then the script requeues the job, and the job, started again, continues with --resume (on
# SLURM_RESTART_COUNT > 0). SLURM holds a requeued job for about 2 minutes first. A
# `scontrol requeue` or a preemption from outside kills every process of the job after
# KillWait instead; the folder's checkpoint resumes exactly all the same.
#
#SBATCH --job-name=dirloco
#SBATCH --nodes=2
#SBATCH --exclusive
#SBATCH --time=12:00:00
#SBATCH --signal=B:TERM@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=dirloco-%j.out
set -uo pipefail

say() { echo "dirloco.sbatch: $*" >&2; }
die() {
    say "$*"
    exit 2
}
usage="usage: sbatch dirloco.sbatch [--worker PATH] [--slots N] [--no-worker-here] [--address ADDR] [--tls CONFIG] [--no-requeue] COORDINATOR run|suite|evolve|relearn ARGS... --out FOLDER"

# The help is the comment at the top of this file; it works outside a job too.
help() {
    sed -n '2,/^set /p' "$0" | grep '^#' | grep -v '^#SBATCH' | sed 's/^# \{0,1\}//'
    exit 0
}
[[ ${1:-} == -h || ${1:-} == --help ]] && help
[[ -n ${SLURM_JOB_ID:-} ]] || die "not inside a SLURM job: submit it with sbatch ($usage)"
worker= slots= here=1 address= scheme=tcp worker_config= requeue=1
while (($#)); do
    case $1 in
        --worker) worker=${2:-}; shift 2 || die "--worker needs a path" ;;
        --slots) slots=${2:-}; shift 2 || die "--slots needs a number" ;;
        --no-worker-here) here=0; shift ;;
        --address) address=${2:-}; shift 2 || die "--address needs an address" ;;
        --tls) scheme=tls worker_config=${2:-}; shift 2 || die "--tls needs the workers' Zenoh config" ;;
        --no-requeue) requeue=0; shift ;;
        -h | --help) help ;;
        -*) die "unknown option $1 ($usage)" ;;
        *) break ;;
    esac
done
(($# >= 2)) || die "no coordinator command given ($usage)"
coordinator=$1 command=$2
shift 2
case $command in
    run | suite | evolve | relearn) ;;
    *) die "$command is not a command this script runs: run, suite, evolve or relearn ($usage)" ;;
esac
program=$(command -v "$coordinator") || die "the coordinator program $coordinator is not found: give its path, or put it on PATH"
if [[ -z $worker ]]; then
    worker=$(dirname "$program")/worker
    [[ -x $worker ]] || worker=$(command -v worker) || die "no worker program beside $program nor on PATH: give --worker PATH"
fi
[[ -x $worker ]] || die "the worker program $worker is not executable"
[[ -z $slots || $slots =~ ^[1-9][0-9]*$ ]] || die "--slots $slots: expected a positive number"
[[ -z $worker_config || -r $worker_config ]] || die "--tls $worker_config: cannot read the workers' Zenoh config"

# What the script needs from the command's own arguments: its folder, its cluster, and that
# it leaves the listening to the script.
out= cluster= resume=0
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
    case ${args[i]} in
        --out) out=${args[i + 1]:-} ;;
        --out=*) out=${args[i]#--out=} ;;
        --cluster) cluster=${args[i + 1]:-} ;;
        --cluster=*) cluster=${args[i]#--cluster=} ;;
        --resume) resume=1 ;;
        --listen | --listen=* | --local-workers | --local-workers=* | --in-process)
            die "${args[i]%%=*} is set by this script (the coordinator listens for the job's workers): leave it out" ;;
    esac
done
[[ -n $out ]] || die "the command needs --out FOLDER, on a file system every node sees"
# A requeued job continues where the last one stopped (a folder not begun starts afresh).
if ((${SLURM_RESTART_COUNT:-0} > 0 && !resume)); then
    args+=(--resume)
fi

if [[ -z $address ]]; then
    # Node names need not resolve to their addresses; SLURM knows each node's address.
    address=$(scontrol show node "$SLURMD_NODENAME" | sed -n 's/.*NodeAddr=\([^ ]*\).*/\1/p')
    [[ -n $address ]] || die "cannot read the NodeAddr of $SLURMD_NODENAME from scontrol: give --address"
fi
# A host name, an IPv4 address or a bracketed IPv6 one: what goes between tcp/ and :PORT.
[[ $address =~ ^([A-Za-z0-9.-]+|\[[0-9A-Fa-f:.]+\])$ && $address != 0.0.0.0 ]] ||
    die "--address $address: expected the host name or address the other nodes reach this one at"
nodes=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | tr '\n' ' ')
worker_nodes=$SLURM_JOB_NUM_NODES
place=()
if ((!here)); then
    ((worker_nodes > 1)) || die "--no-worker-here on a job of one node leaves no node for workers"
    worker_nodes=$((worker_nodes - 1))
    place=(--exclude="$SLURMD_NODENAME")
fi

mkdir -p "$out" || die "cannot create $out"
rm -f "$out/listening" "$out/connect"
stopping=0
interrupted=0
workers_pid=
# The end, whenever the coordinator ends: the workers with it, and after a stop by the time
# limit's signal, the job back in the queue.
finish() {
    local code=$1 state=
    # Whether SLURM itself is ending the job (scancel, scontrol requeue, a preemption: every
    # process got SIGTERM) or only this script was signalled (the time limit's
    # --signal=B:TERM), the job's state says: RUNNING in the second case only.
    ((stopping)) && state=$(scontrol show job -o "$SLURM_JOB_ID" | grep -o 'JobState=[A-Z_]*')
    if [[ -n $workers_pid ]]; then
        # SIGTERM to the workers' step (the script's first, so step 0): each worker finishes
        # what it runs (here nothing) and exits, and srun with them.
        scancel --quiet --signal=TERM "$SLURM_JOB_ID.0" 2>/dev/null || kill -TERM "$workers_pid" 2>/dev/null
        wait "$workers_pid" 2>/dev/null
    fi
    if [[ $code == 130 && $state == JobState=RUNNING ]] && ((requeue)); then
        say "stopped before the time limit; requeueing job $SLURM_JOB_ID, which resumes when it starts again (SLURM holds it about 2 minutes)"
        scontrol requeue "$SLURM_JOB_ID" || say "scontrol requeue failed: submit the same command again to continue (it resumes)"
    elif ((stopping)); then
        say "stopped (${state:-JobState unknown}); a requeued job resumes by itself, else the same command with --resume continues"
    elif ((code == 130)); then
        say "stopped; the same command with --resume continues it"
    fi
    exit "$code"
}

trap 'stopping=1 interrupted=1; kill -TERM "$coordinator_pid" 2>/dev/null' TERM INT
say "job $SLURM_JOB_ID (restart ${SLURM_RESTART_COUNT:-0}) on $nodes: coordinator $command on $SLURMD_NODENAME"
"$program" "$command" "${args[@]}" --listen "$scheme/0.0.0.0:0" --local-workers 0 &
coordinator_pid=$!

# The coordinator chose its port: wait for it to say which.
until [[ -s $out/listening ]]; do
    if ! kill -0 "$coordinator_pid" 2>/dev/null; then
        wait "$coordinator_pid"
        code=$?
        say "the coordinator ended (exit $code) before it listened: its message is above"
        finish "$code"
    fi
    sleep 0.2
done
port=$(sed -n '1s/.*:\([0-9][0-9]*\)$/\1/p' "$out/listening")
[[ -n $port ]] || die "cannot read the port from $out/listening: $(head -n 1 "$out/listening")"
endpoint=$scheme/$address:$port
echo "$endpoint" >"$out/connect"
say "workers connect to $endpoint (in $out/connect); one on each of $worker_nodes node(s)"

# One worker per node with every CPU the job has there (--whole); each names itself after
# its node, so that dispatch.csv shows where every evaluation ran.
serve=(serve --connect "$endpoint" ${cluster:+--cluster "$cluster"} ${worker_config:+--zenoh-config "$worker_config"})
export DIRLOCO_SLOTS=$slots
srun --whole --nodes="$worker_nodes" --ntasks-per-node=1 --kill-on-bad-exit=0 "${place[@]}" \
    bash -c 'exec "$@" --name "$SLURMD_NODENAME" --slots "${DIRLOCO_SLOTS:-$SLURM_CPUS_ON_NODE}"' \
    worker "$worker" "${serve[@]}" &
workers_pid=$!

while :; do
    interrupted=0
    wait "$coordinator_pid"
    code=$?
    ((interrupted)) || break
done
finish "$code"
