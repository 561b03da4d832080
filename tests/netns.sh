#!/usr/bin/env bash
# Three hosts as network namespaces: a coordinator in one, a worker in each of the other two,
# over TCP on their own addresses (veth pairs 10.201.1.0/24 and 10.201.2.0/24).
#
#   tests/netns.sh BIN_DIR OUT_DIR
#
# BIN_DIR holds the built coordinator and worker; the run goes to OUT_DIR/run and the logs
# beside it. Exits 77 (skipped) where namespaces cannot be made (not root, no ip, a sandbox).
set -euo pipefail
bin=$1
out=$2
. "$(dirname "$0")/namespaces.sh"
make_hosts "dl$$" 10.201 2

mkdir -p "$out"
ip netns exec "$c" "$bin/coordinator" run spider9 --target 20 --seed 3 --population 20 --duration 5 --generations 3 \
    --local-workers 0 --listen tcp/0.0.0.0:7447 --cluster hosts --out "$out/run" >"$out/coordinator.log" 2>&1 &
coordinator=$!
pids+=("$coordinator")
for i in 0 1; do
    RUST_LOG=info ip netns exec "${hosts[$i]}" "$bin/worker" serve --cluster hosts --slots 1 --name "host$i" \
        --connect "tcp/10.201.$((i + 1)).1:7447" >"$out/worker$i.log" 2>&1 &
    pids+=("$!")
done
if wait "$coordinator"; then
    echo "the run finished: $out/run"
else
    status=$?
    echo "the coordinator failed ($status):" >&2
    cat "$out/coordinator.log" >&2
    exit 1
fi
