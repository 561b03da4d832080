#!/usr/bin/env bash
# The coordinator at the scale of a lab, on one machine: N no-op worker processes (one slot
# each, `worker serve --noop`) spread over H network namespaces ("hosts", each with its own
# veth link and address) against one coordinator in its own namespace, which sends rounds of
# jobs (`coordinator bench --noop`). Prints the bench's rates and delivery counts, and the
# coordinator's CPU seconds and peak memory (GNU time).
#
#   tests/scale.sh BIN_DIR N H [JOBS ROUNDS]      e.g. tests/scale.sh target/ci 100 4 20000 5
#
# Needs root and iproute2 for the namespaces; exits 77 (skipped) where they cannot be made.
set -euo pipefail
bin=$1
n=$2
h=$3
jobs=${4:-20000}
rounds=${5:-5}
skip() { echo "SKIP: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "creating network namespaces needs root"
command -v ip >/dev/null || skip "the ip command (iproute2) is missing"
[ -x /usr/bin/time ] || skip "GNU time (/usr/bin/time) is missing"

tag=ds$$
c=${tag}c
pids=()
hosts=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    for ns in "$c" "${hosts[@]}"; do ip netns del "$ns" 2>/dev/null || true; done
}
trap cleanup EXIT

ip netns add "$c" 2>/dev/null || skip "cannot create network namespaces here"
ip -n "$c" link set lo up
for i in $(seq 0 $((h - 1))); do
    ns=${tag}h$i
    hosts+=("$ns")
    net=10.203.$((i + 1))
    ip netns add "$ns"
    ip -n "$ns" link set lo up
    ip link add "${tag}c$i" netns "$c" type veth peer name "${tag}w$i" netns "$ns"
    ip -n "$c" addr add "$net.1/24" dev "${tag}c$i"
    ip -n "$ns" addr add "$net.2/24" dev "${tag}w$i"
    ip -n "$c" link set "${tag}c$i" up
    ip -n "$ns" link set "${tag}w$i" up
done

logs=$(mktemp -d)
for k in $(seq 0 $((n - 1))); do
    i=$((k % h))
    ip netns exec "${tag}h$i" "$bin/worker" serve --noop --slots 1 --name "w$k" --cluster scale \
        --connect "tcp/10.203.$((i + 1)).1:7447" >"$logs/w$k.log" 2>&1 &
    pids+=($!)
done
echo "scale: $n no-op workers over $h namespaces; logs in $logs"
ip netns exec "$c" /usr/bin/time -f "coordinator: %U s user, %S s system, %e s wall, peak memory %M KiB" \
    "$bin/coordinator" bench --noop --local-workers 0 --listen tcp/0.0.0.0:7447 --cluster scale \
    --min-slots "$n" --jobs "$jobs" --rounds "$rounds" 2>&1 | grep -v "plain TCP" || { echo "scale: the bench failed"; exit 1; }
