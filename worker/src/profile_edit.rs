//! Sim profiles from the command line: `--profile FILE.toml` and `--set section.key=value`.

use protocol::SimProfile;

/// Reads a sim profile TOML file (the form `worker profile` prints).
pub fn load(path: &std::path::Path) -> anyhow::Result<SimProfile> {
    Ok(protocol::files::load_profile(path)?)
}

/// Returns `profile` with the setting at the dotted `key` replaced by `value`
/// ([`protocol::settings::set`]).
pub fn set(profile: &SimProfile, assignment: &str) -> anyhow::Result<SimProfile> {
    protocol::settings::set(profile, assignment).map_err(anyhow::Error::msg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_values_and_refuses_unknown_ones() {
        let p = SimProfile::default();
        let q = set(&p, "servo.p_gain=2").unwrap();
        assert_eq!(q.servo.p_gain, 2.0);
        let q = set(&q, "physics.joints=impulse").unwrap();
        assert_eq!(q.physics.joints, protocol::JointModel::Impulse);
        assert_eq!(set(&p, "physics.substeps=3").unwrap().physics.substeps, 3);
        assert!(set(&p, "servo.pgain=2").unwrap_err().to_string().contains("p_gain"));
        assert!(set(&p, "servo=2").is_err());
        assert!(set(&p, "physics.substeps=many").is_err());
        assert!(set(&p, "nothing").is_err());
    }
}
