//! Sim profiles from the command line: `--profile FILE.toml` and `--set section.key=value`.

use anyhow::{Context, bail};
use protocol::SimProfile;

/// Reads a sim profile TOML file (the form `worker profile` prints).
pub fn load(path: &std::path::Path) -> anyhow::Result<SimProfile> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("{}: not a valid sim profile", path.display()))
}

/// Returns `profile` with the setting at the dotted `key` replaced by `value`, read as a TOML
/// value (`2`, `1e-3`, `true`, `"impulse"` or a bare word, `[0.1, 0.1, 0.05]`).
pub fn set(profile: &SimProfile, assignment: &str) -> anyhow::Result<SimProfile> {
    let (key, raw) = assignment.split_once('=').with_context(|| format!("`--set {assignment}`: expected KEY=VALUE"))?;
    let key = key.trim();
    let mut doc = toml::Value::try_from(profile).context("serialising the profile")?;
    let mut at = &mut doc;
    let parts: Vec<&str> = key.split('.').collect();
    for (depth, part) in parts.iter().enumerate() {
        let table = at.as_table_mut().with_context(|| format!("`{key}`: `{}` is not a section", parts[..depth].join(".")))?;
        if !table.contains_key(*part) {
            bail!("`{key}`: no setting `{part}` here (there are: {})", table.keys().cloned().collect::<Vec<_>>().join(", "));
        }
        at = table.get_mut(*part).expect("checked above");
    }
    if at.is_table() {
        bail!("`{key}` is a section, not a setting");
    }
    let raw = raw.trim();
    let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    // Integers are accepted where a float is expected.
    *at = match (&*at, value) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (_, v) => v,
    };
    doc.try_into::<SimProfile>().with_context(|| format!("`--set {assignment}`: not a valid value for `{key}`"))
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
