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
. "$(dirname "$0")/namespaces.sh"
[ -x /usr/bin/time ] || skip "GNU time (/usr/bin/time) is missing"
make_hosts "ds$$" 10.203 "$h"

logs=$(mktemp -d)
for k in $(seq 0 $((n - 1))); do
    i=$((k % h))
    ip netns exec "${hosts[$i]}" "$bin/worker" serve --noop --slots 1 --name "w$k" --cluster scale \
        --connect "tcp/10.203.$((i + 1)).1:7447" >"$logs/w$k.log" 2>&1 &
    pids+=($!)
done
echo "scale: $n no-op workers over $h namespaces; logs in $logs"
ip netns exec "$c" /usr/bin/time -f "coordinator: %U s user, %S s system, %e s wall, peak memory %M KiB" \
    "$bin/coordinator" bench --noop --local-workers 0 --listen tcp/0.0.0.0:7447 --cluster scale \
    --min-slots "$n" --jobs "$jobs" --rounds "$rounds" 2>&1 | grep -v "plain TCP" || { echo "scale: the bench failed"; exit 1; }
