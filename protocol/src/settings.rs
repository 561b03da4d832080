//! `--set section.key=value` on any settings struct (a sim profile, an experiment config): the
//! struct goes through its TOML form, so the key names and the validation are the file's.

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Returns `settings` with the setting at the dotted `key` of `assignment` (`KEY=VALUE`)
/// replaced by VALUE, read as a TOML value (`2`, `1e-3`, `true`, `"impulse"` or a bare word,
/// `[0.1, 0.1, 0.05]`). An unknown key names the keys that are there.
pub fn set<T: Serialize + DeserializeOwned>(settings: &T, assignment: &str) -> Result<T, String> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| format!("`--set {assignment}`: expected KEY=VALUE"))?;
    let key = key.trim();
    let mut doc =
        toml::Value::try_from(settings).map_err(|e| format!("serialising the settings: {e}"))?;
    let mut at = &mut doc;
    let parts: Vec<&str> = key.split('.').collect();
    for (depth, part) in parts.iter().enumerate() {
        let table = at
            .as_table_mut()
            .ok_or_else(|| format!("`{key}`: `{}` is not a section", parts[..depth].join(".")))?;
        if !table.contains_key(*part) {
            return Err(format!(
                "`{key}`: no setting `{part}` here (there are: {})",
                table.keys().cloned().collect::<Vec<_>>().join(", ")
            ));
        }
        at = table.get_mut(*part).expect("checked above");
    }
    if at.is_table() {
        return Err(format!("`{key}` is a section, not a setting"));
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
    doc.try_into::<T>()
        .map_err(|e| format!("`--set {assignment}`: not a valid value for `{key}`: {e}"))
}
