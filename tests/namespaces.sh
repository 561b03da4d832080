# Network namespaces as hosts, for tests/netns.sh and tests/scale.sh (sourced, not run).
#
#   make_hosts TAG NET H    a namespace TAGc (the coordinator's) and H namespaces TAGh0...,
#                           host i linked to TAGc by a veth pair on NET.(i+1).0/24, the
#                           coordinator side .1, the host .2; $c and ${hosts[@]} name them.
# Skips (exit 77) where namespaces cannot be made; an EXIT trap kills ${pids[@]} and deletes
# the namespaces.

skip() { echo "SKIP: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "creating network namespaces needs root"
command -v ip >/dev/null || skip "the ip command (iproute2) is missing"

pids=()
hosts=()
c=
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    for ns in "$c" "${hosts[@]}"; do [ -n "$ns" ] && ip netns del "$ns" 2>/dev/null || true; done
}
trap cleanup EXIT

make_hosts() {
    local tag=$1 net=$2 h=$3 i ns
    c=${tag}c
    ip netns add "$c" 2>/dev/null || skip "cannot create network namespaces here"
    ip -n "$c" link set lo up
    for i in $(seq 0 $((h - 1))); do
        ns=${tag}h$i
        hosts+=("$ns")
        ip netns add "$ns"
        ip -n "$ns" link set lo up
        ip link add "${tag}c$i" netns "$c" type veth peer name "${tag}w$i" netns "$ns"
        ip -n "$c" addr add "$net.$((i + 1)).1/24" dev "${tag}c$i"
        ip -n "$ns" addr add "$net.$((i + 1)).2/24" dev "${tag}w$i"
        ip -n "$c" link set "${tag}c$i" up
        ip -n "$ns" link set "${tag}w$i" up
    done
}
