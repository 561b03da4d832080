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
skip() { echo "SKIP: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "creating network namespaces needs root"
command -v ip >/dev/null || skip "the ip command (iproute2) is missing"

tag=dl$$
c=${tag}c
hosts=("${tag}a" "${tag}b")
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    for ns in "$c" "${hosts[@]}"; do ip netns del "$ns" 2>/dev/null || true; done
}
trap cleanup EXIT

ip netns add "$c" 2>/dev/null || skip "cannot create network namespaces here"
ip -n "$c" link set lo up
for i in 0 1; do
    ns=${hosts[$i]}
    net=10.201.$((i + 1))
    ip netns add "$ns"
    ip -n "$ns" link set lo up
    ip link add "${tag}c$i" netns "$c" type veth peer name "${tag}w$i" netns "$ns"
    ip -n "$c" addr add "$net.1/24" dev "${tag}c$i"
    ip -n "$ns" addr add "$net.2/24" dev "${tag}w$i"
    ip -n "$c" link set "${tag}c$i" up
    ip -n "$ns" link set "${tag}w$i" up
done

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
