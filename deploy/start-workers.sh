#!/usr/bin/env bash
# Starts `worker serve` on a list of hosts over ssh, detached, one worker per host.
#
#   deploy/start-workers.sh HOSTS_FILE COORDINATOR_ENDPOINT [worker serve options...]
#   deploy/start-workers.sh --stop HOSTS_FILE
#
# HOSTS_FILE: one ssh destination per line (user@host or an ~/.ssh/config alias); blank lines
# and # comments are skipped. A line may add the slots for that host: "lab-pc-07 6" (then
# do not pass --slots among the options).
# Each host needs the worker binary on its PATH or at $DIRLOCO_WORKER (default
# ~/.cargo/bin/worker), e.g. after `cargo install --path worker` there, or a copy of
# target/release/worker. Logs go to ~/dirloco-worker.log on each host, the pid to
# ~/dirloco-worker.pid (which --stop uses).
#
# Example:
#   deploy/start-workers.sh hosts.txt tcp/10.0.0.5:7447 --cluster lab
#   deploy/start-workers.sh hosts.txt tls/coord.lab.example:7447 --zenoh-config /etc/dirloco/worker-tls.json5
# For workers that survive reboots, use the systemd unit (deploy/dirloco-worker.service).
set -euo pipefail
usage() { sed -n '2,/^set /p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; exit 2; }
stop=false
if [ "${1:-}" = "--stop" ]; then stop=true; shift; fi
[ $# -ge 1 ] || usage
hosts=$1
shift
[ -r "$hosts" ] || { echo "cannot read the hosts file $hosts" >&2; exit 2; }
if ! $stop; then
    [ $# -ge 1 ] || usage
    endpoint=$1
    shift
fi
worker=${DIRLOCO_WORKER:-'$(command -v worker || echo ~/.cargo/bin/worker)'}
quoted=$(printf ' %q' "$@")
failed=0
while read -r host slots _; do
    case "$host" in ''|'#'*) continue ;; esac
    if $stop; then
        # SIGTERM: the worker finishes its jobs in progress, then exits.
        cmd="if test -f ~/dirloco-worker.pid && kill -TERM \$(cat ~/dirloco-worker.pid) 2>/dev/null; then rm -f ~/dirloco-worker.pid; echo stopping; else echo 'no worker running'; fi"
    else
        slot_arg=${slots:+--slots $slots}
        cmd="w=$worker; test -x \"\$w\" || { echo \"no worker binary at \$w\"; exit 3; }; nohup \"\$w\" serve --connect $endpoint $slot_arg$quoted >>~/dirloco-worker.log 2>&1 </dev/null & echo \$! >~/dirloco-worker.pid; echo started pid \$!"
    fi
    if out=$(ssh -o BatchMode=yes -o ConnectTimeout=10 -n "$host" "$cmd" 2>&1); then
        echo "$host: $out"
    else
        echo "$host: FAILED: $out" >&2
        failed=$((failed + 1))
    fi
done <"$hosts"
if [ "$failed" -gt 0 ]; then
    echo "$failed host(s) failed" >&2
    exit 1
fi
