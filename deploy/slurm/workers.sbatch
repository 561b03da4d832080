#!/usr/bin/env bash
# A job of workers only: one `worker serve` per node, joining a coordinator that already runs
# (a dirloco.sbatch job, or one started by hand). A lab adds nodes to a running evolution
# this way, or borrows a preemptible partition: a worker job cancelled or preempted mid-batch
# loses nothing, since the coordinator gives its jobs to another worker.
#
#   sbatch [SBATCH OPTIONS] workers.sbatch [OPTIONS] FOLDER|ENDPOINT
#
# FOLDER is the output folder of a dirloco.sbatch job (its `connect` file says where the
# coordinator listens); ENDPOINT is tcp/HOST:PORT or tls/HOST:PORT. Without either, the
# environment's DIRLOCO_CONNECT is used.
#
# Options:
#   --worker PATH      the worker program (default: `worker` on PATH)
#   --slots N          simulations per worker (default: the CPUs SLURM gives its node)
#   --cluster NAME     the coordinator's --cluster, if it has one
#   --tls CONFIG       the workers' Zenoh config for a tls/ endpoint (deploy/worker-tls.json5)
#
#SBATCH --job-name=dirloco-workers
#SBATCH --nodes=1
#SBATCH --exclusive
#SBATCH --time=4:00:00
#SBATCH --output=dirloco-workers-%j.out
set -uo pipefail

say() { echo "workers.sbatch: $*" >&2; }
die() {
    say "$*"
    exit 2
}
usage="usage: sbatch workers.sbatch [--worker PATH] [--slots N] [--cluster NAME] [--tls CONFIG] FOLDER|tcp/HOST:PORT"

# The help is the comment at the top of this file; it works outside a job too.
help() {
    sed -n '2,/^set /p' "$0" | grep '^#' | grep -v '^#SBATCH' | sed 's/^# \{0,1\}//'
    exit 0
}
[[ ${1:-} == -h || ${1:-} == --help ]] && help
[[ -n ${SLURM_JOB_ID:-} ]] || die "not inside a SLURM job: submit it with sbatch ($usage)"
worker=worker slots= cluster= worker_config=
while (($#)); do
    case $1 in
        --worker) worker=${2:-}; shift 2 || die "--worker needs a path" ;;
        --slots) slots=${2:-}; shift 2 || die "--slots needs a number" ;;
        --cluster) cluster=${2:-}; shift 2 || die "--cluster needs a name" ;;
        --tls) worker_config=${2:-}; shift 2 || die "--tls needs the workers' Zenoh config" ;;
        -h | --help) help ;;
        -*) die "unknown option $1 ($usage)" ;;
        *) break ;;
    esac
done
(($# <= 1)) || die "one coordinator to join, got $* ($usage)"
target=${1:-${DIRLOCO_CONNECT:-}}
[[ -n $target ]] || die "no coordinator to join: give its folder or endpoint, or set DIRLOCO_CONNECT ($usage)"
if [[ -d $target ]]; then
    [[ -s $target/connect ]] || die "$target has no connect file: is a dirloco.sbatch job running with --out $target?"
    endpoint=$(head -n 1 "$target/connect")
else
    endpoint=$target
fi
# An endpoint a worker can connect to: a link, a host (a name, an IPv4 or a [IPv6] address)
# that is no wildcard, and a port.
[[ $endpoint =~ ^(tcp|tls)/([A-Za-z0-9.-]+|\[[0-9A-Fa-f:.]+\]):([0-9]+)$ ]] ||
    die "$endpoint is not an endpoint to connect to: expected tcp/HOST:PORT or tls/HOST:PORT"
host=${BASH_REMATCH[2]} port=${BASH_REMATCH[3]}
[[ $host != 0.0.0.0 && $host != "[::]" ]] || die "$endpoint is where the coordinator listens, not an address to reach it at: give its node's address"
((port >= 1 && port <= 65535)) || die "$endpoint: the port $port is out of range"
program=$(command -v "$worker") || die "the worker program $worker is not found: give --worker PATH"
[[ -z $slots || $slots =~ ^[1-9][0-9]*$ ]] || die "--slots $slots: expected a positive number"
[[ -z $worker_config || -r $worker_config ]] || die "--tls $worker_config: cannot read the workers' Zenoh config"

nodes=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | tr '\n' ' ')
say "job $SLURM_JOB_ID: a worker on each of $nodes joining $endpoint"
export DIRLOCO_SLOTS=$slots
# As in dirloco.sbatch: every CPU of the job on each node, the worker named after its node.
# A cancelled job's SIGTERM reaches each worker, which finishes its jobs if it is given time.
exec srun --whole --ntasks-per-node=1 --kill-on-bad-exit=0 \
    bash -c 'exec "$@" --name "$SLURMD_NODENAME" --slots "${DIRLOCO_SLOTS:-$SLURM_CPUS_ON_NODE}"' \
    worker "$program" serve --connect "$endpoint" ${cluster:+--cluster "$cluster"} ${worker_config:+--zenoh-config "$worker_config"}
