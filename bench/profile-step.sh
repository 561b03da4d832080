#!/usr/bin/env bash
# Where a physics step's time goes, per robot: perf samples of `worker bench ROBOT`, summed by
# the part of rapier (and nalgebra, parry) each sampled function belongs to.
#
#   bench/profile-step.sh WORKER_BIN ROBOT [EVALUATIONS]     e.g. bench/profile-step.sh target/ci/worker spider17 3
#
# Needs perf (linux-perf). The shares are of this process's CPU samples, so they hold on a
# busy machine; the absolute times do not.
set -euo pipefail
worker=$1
robot=$2
evaluations=${3:-3}
command -v perf >/dev/null || { echo "profile-step: perf is missing (apt install linux-perf)" >&2; exit 1; }
data=$(mktemp)
trap 'rm -f "$data"' EXIT
perf record -q -F 999 -o "$data" "$worker" bench "$robot" --evaluations "$evaluations" >/dev/null 2>&1
perf report -i "$data" --stdio --no-children --sort symbol 2>/dev/null | awk -v robot="$robot" '
    /^ *[0-9.]+%/ {
        share = $1; sub("%", "", share); name = $0
        if (name ~ /quadform|update_mass_matrix/) part = "mass matrix"
        else if (name ~ /linalg::lu/) part = "LU factorisation and solves"
        else if (name ~ /forward_kinematics|update_acceleration|update_velocities|fill_jacobians|body_to_parent|integrate/) part = "multibody kinematics"
        else if (name ~ /joint_constraint|unit_joint|JointConstraint/) part = "joint and motor constraints"
        else if (name ~ /contact_constraint|ContactConstraint|GenericRhs/) part = "contact constraints"
        else if (name ~ /narrow_phase|contact_manifold|parry3d::query|support_f|PackedFeatureId/) part = "narrow phase (contacts)"
        else if (name ~ /broad_phase|bvh|compute_aabb/) part = "broad phase"
        else if (name ~ /staged_island_solver|island/) part = "solver set-up"
        else if (name ~ /dirloco|worker::/) part = "dirloco (CPG, servos, sampling)"
        else part = "other"
        sum[part] += share; total += share
    }
    END {
        printf "%s:", robot
        n = split("mass matrix|LU factorisation and solves|multibody kinematics|joint and motor constraints|contact constraints|narrow phase (contacts)|broad phase|solver set-up|dirloco (CPG, servos, sampling)|other", parts, "|")
        for (i = 1; i <= n; i++) printf " %s %.1f%%;", parts[i], sum[parts[i]]
        printf " (of %.1f%% sampled)\n", total
    }'
