//! The directed-locomotion fitness of the paper (§4, Eq. 1-5; MODEL.md §6).
//!
//! It is a pure function of the core's sampled planar path, the robot's heading at T0 and the
//! target angle. The projection uses the vector form, which stays finite at every angle (the
//! original's `tan(β0)` line form blows up at ±90°).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The constants of the fitness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitnessSettings {
    /// The penalty factor f_p of Eq. 3. Default 0.01 (the paper's value).
    pub penalty_factor: f64,
    /// ε of Eq. 5, so that a robot that does not move scores 0. Default 1e-10.
    pub epsilon: f64,
}

impl Default for FitnessSettings {
    fn default() -> Self {
        FitnessSettings { penalty_factor: 0.01, epsilon: 1e-10 }
    }
}

/// Every component of the fitness of one evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fitness {
    /// δ (rad, in [0, π]): the angle between the target direction and the displacement (Eq. 1).
    pub delta: f64,
    /// The signed distance travelled along the target direction (m, Eq. 2).
    pub dist_projection: f64,
    /// f_p times the distance of the end point from the target line (Eq. 3).
    pub penalty: f64,
    /// The length of the sampled path (m).
    pub length_tra: f64,
    /// Eq. 5.
    pub fitness: f64,
}

/// Wraps an angle difference into [0, π] (Eq. 1).
pub fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI { 2.0 * PI - d } else { d }
}

/// Computes Eq. 1-5.
///
/// * `path`: the core's planar positions at the path-sampling instants, T0 first and T1 last;
/// * `heading`: the robot's heading at T0 (rad, counter-clockwise from +x);
/// * `target`: the target angle relative to the heading (rad, + is counter-clockwise, to the
///   robot's left).
///
/// A path with fewer than two points is treated as no motion.
pub fn directed_locomotion(
    path: &[[f64; 2]],
    heading: f64,
    target: f64,
    settings: &FitnessSettings,
) -> Fitness {
    let c0 = path.first().copied().unwrap_or([0.0, 0.0]);
    let c1 = path.last().copied().unwrap_or(c0);
    let beta0 = heading + target;
    let d = [c1[0] - c0[0], c1[1] - c0[1]];
    let beta1 = libm::atan2(d[1], d[0]);
    let delta = angle_between(beta1, beta0);
    let u = [libm::cos(beta0), libm::sin(beta0)];
    let dist_projection = d[0] * u[0] + d[1] * u[1];
    let off = [d[0] - dist_projection * u[0], d[1] - dist_projection * u[1]];
    let penalty = settings.penalty_factor * libm::hypot(off[0], off[1]);
    let length_tra: f64 =
        path.windows(2).map(|w| libm::hypot(w[1][0] - w[0][0], w[1][1] - w[0][1])).sum();
    let fitness = dist_projection.abs() / (length_tra + settings.epsilon)
        * (dist_projection / (delta + 1.0) - penalty);
    Fitness { delta, dist_projection, penalty, length_tra, fitness }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: FitnessSettings = FitnessSettings { penalty_factor: 0.01, epsilon: 1e-10 };

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-9, "{a} != {b}");
    }

    #[test]
    fn straight_along_the_target() {
        // Heading −90° (the core's slot 0 faces −y), target 0: walk 1 m along −y.
        let f = directed_locomotion(&[[0.0, 0.0], [0.0, -0.5], [0.0, -1.0]], -PI / 2.0, 0.0, &S);
        close(f.delta, 0.0);
        close(f.dist_projection, 1.0);
        close(f.penalty, 0.0);
        close(f.length_tra, 1.0);
        close(f.fitness, 1.0); // |1| / 1 · (1 / 1 − 0)
    }

    #[test]
    fn backwards_is_negative() {
        let f = directed_locomotion(&[[0.0, 0.0], [-2.0, 0.0]], 0.0, 0.0, &S);
        close(f.delta, PI);
        close(f.dist_projection, -2.0);
        close(f.penalty, 0.0);
        close(f.fitness, 2.0 / 2.0 * (-2.0 / (PI + 1.0)));
        assert!(f.fitness < 0.0);
    }

    #[test]
    fn ninety_degrees_off() {
        let f = directed_locomotion(&[[0.0, 0.0], [0.0, 3.0]], 0.0, 0.0, &S);
        close(f.delta, PI / 2.0);
        close(f.dist_projection, 0.0);
        close(f.penalty, 0.03);
        close(f.fitness, 0.0); // |distProjection| = 0 cancels the penalty
    }

    #[test]
    fn the_wrap_near_plus_minus_pi() {
        // Target direction 179°, displacement towards −179°: 2° apart, not 358°.
        let t = 179f64.to_radians();
        let end = [libm::cos(-179f64.to_radians()), libm::sin(-179f64.to_radians())];
        let f = directed_locomotion(&[[0.0, 0.0], end], 0.0, t, &S);
        close(f.delta, 2f64.to_radians());
        assert!(f.dist_projection > 0.99);
        close(angle_between(-PI + 0.01, PI - 0.01), 0.02);
        close(angle_between(3.0 * PI, 0.0), PI);
        close(angle_between(-0.5, 0.5), 1.0);
    }

    #[test]
    fn no_motion_scores_zero_not_nan() {
        let f = directed_locomotion(&[[0.3, 0.4], [0.3, 0.4], [0.3, 0.4]], 1.0, 0.5, &S);
        assert_eq!(f.fitness, 0.0);
        assert_eq!(f.length_tra, 0.0);
        assert!(f.delta.is_finite());
        let empty = directed_locomotion(&[], 0.0, 0.0, &S);
        assert_eq!(empty.fitness, 0.0);
    }

    #[test]
    fn figure_3_a_longer_path_to_the_same_end_scores_lower() {
        let target = 20f64.to_radians();
        let end = [1.0, 0.2];
        let tra1 = directed_locomotion(&[[0.0, 0.0], [0.5, 0.1], end], 0.0, target, &S);
        let tra2 = directed_locomotion(&[[0.0, 0.0], [0.2, 0.8], [0.9, 0.9], end], 0.0, target, &S);
        assert_eq!(tra1.dist_projection, tra2.dist_projection);
        assert_eq!(tra1.delta, tra2.delta);
        assert!(tra2.length_tra > tra1.length_tra);
        assert!(tra1.fitness > tra2.fitness, "{} vs {}", tra1.fitness, tra2.fitness);
    }

    #[test]
    fn each_paper_target_and_the_sign_convention() {
        // Heading −90°: +40° is 40° to the robot's left, i.e. counter-clockwise, towards +x.
        let heading = -PI / 2.0;
        for deg in [-40.0f64, -20.0, 0.0, 20.0, 40.0] {
            let dir = heading + deg.to_radians();
            let end = [2.0 * libm::cos(dir), 2.0 * libm::sin(dir)];
            let f = directed_locomotion(&[[0.0, 0.0], end], heading, deg.to_radians(), &S);
            close(f.delta, 0.0);
            close(f.dist_projection, 2.0);
            close(f.fitness, 2.0);
            // The same walk judged against the mirrored target is δ = 2|deg| off.
            let mirrored = directed_locomotion(&[[0.0, 0.0], end], heading, -deg.to_radians(), &S);
            close(mirrored.delta, (2.0 * deg).abs().to_radians());
        }
        // Walking towards +x from heading −90° is 90° to the left: target +90 matches.
        let left = directed_locomotion(&[[0.0, 0.0], [1.0, 0.0]], heading, 40f64.to_radians(), &S);
        close(left.delta, 50f64.to_radians());
        let right =
            directed_locomotion(&[[0.0, 0.0], [1.0, 0.0]], heading, -40f64.to_radians(), &S);
        close(right.delta, 130f64.to_radians());
    }

    #[test]
    fn penalty_and_fitness_on_a_hand_example() {
        // Target along +x; end at (3, 4): dist 3, off-line 4, path 5 (straight), δ = atan2(4, 3).
        let f = directed_locomotion(&[[0.0, 0.0], [3.0, 4.0]], 0.0, 0.0, &S);
        let delta = libm::atan2(4.0, 3.0);
        close(f.delta, delta);
        close(f.dist_projection, 3.0);
        close(f.penalty, 0.04);
        close(f.length_tra, 5.0);
        close(f.fitness, 3.0 / 5.0 * (3.0 / (delta + 1.0) - 0.04));
    }
}
