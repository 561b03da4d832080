//! The servo law of an active hinge (MODEL.md §3): a velocity servo.
//!
//! At every controller update the commanded speed is ω = P·(θ_target − θ), capped at the speed
//! limit; the motor then drives that speed until the next update, within its torque limit.

use protocol::profile::ServoSettings;

/// The hinge angle (rad) a CPG output in [−1, 1] asks for.
pub fn target_angle(output: f64, servo: &ServoSettings) -> f64 {
    output.clamp(-1.0, 1.0) * servo.range_deg.to_radians()
}

/// The speed (rad/s) to command for a hinge at `angle` that should reach `target`.
pub fn commanded_speed(target: f64, angle: f64, servo: &ServoSettings) -> f64 {
    (servo.p_gain * (target - angle)).clamp(-servo.max_speed, servo.max_speed)
}

/// The angle an ideal servo of this law reaches after `updates` controller periods of `dt`
/// seconds, from `start` towards a constant `target`, if neither limit binds: the error
/// shrinks by the factor (1 − P·dt) per update.
pub fn predicted_angle(
    start: f64,
    target: f64,
    updates: u32,
    dt: f64,
    servo: &ServoSettings,
) -> f64 {
    target + (start - target) * (1.0 - servo.p_gain * dt).powi(updates as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_proportional_and_capped() {
        let s = protocol::SimProfile::default().servo;
        assert_eq!(commanded_speed(0.5, 0.0, &s), 0.9 * 0.5);
        let fast = ServoSettings { p_gain: 100.0, ..s.clone() };
        assert_eq!(commanded_speed(1.0, 0.0, &fast), s.max_speed);
        assert_eq!(commanded_speed(-1.0, 0.0, &fast), -s.max_speed);
        assert_eq!(target_angle(2.0, &s), 45f64.to_radians());
        assert_eq!(predicted_angle(0.0, 1.0, 0, 0.125, &s), 0.0);
        assert!((predicted_angle(0.0, 1.0, 1, 0.125, &s) - 0.1125).abs() < 1e-12);
    }
}
