//! Reading robot files in the Revolve YAML format (MODEL.md §1).
//!
//! The parser walks the YAML tree by hand rather than through serde, so that every error can
//! name the file, the line, and the module by id and path from the core.

use crate::body::{Body, BodyError, BodyErrorKind, Module, ModuleKind};
use saphyr::{LoadableYamlNode, MarkedYaml, Scalar, YamlData};

/// Keys a module may carry. `params` (colours) and `label` exist in some files and are ignored.
const MODULE_KEYS: &[&str] = &["id", "type", "orientation", "slot", "children", "params", "label"];

/// Parses a Revolve robot file's text. `source_name` (usually the file path) and `robot_name`
/// (usually the file stem) are used in errors and as [`Body::name`].
pub fn parse(text: &str, source_name: &str, robot_name: &str) -> Result<Body, BodyError> {
    let whole = |kind| BodyError::whole(source_name, kind);
    let docs =
        MarkedYaml::load_from_str(text).map_err(|e| whole(BodyErrorKind::Yaml(e.to_string())))?;
    let doc = docs.first().ok_or_else(|| whole(BodyErrorKind::MissingField("body".into())))?;
    let root = mapping_get(doc, "body").ok_or_else(|| BodyError {
        line: Some(doc.span.start.line()),
        ..whole(BodyErrorKind::MissingField("body".into()))
    })?;

    let mut parser = Parser { source_name, modules: Vec::new(), lines: Vec::new() };
    parser.module(root, None, 0, "")?;
    let body = Body { name: robot_name.to_string(), modules: parser.modules };
    body.validate().map_err(|mut e| {
        e.source_name = source_name.to_string();
        e.line = e.index.map(|i| parser.lines[i]);
        e
    })?;
    Ok(body)
}

struct Parser<'a> {
    source_name: &'a str,
    modules: Vec<Module>,
    lines: Vec<usize>,
}

impl Parser<'_> {
    /// Appends `node` and then its subtree, depth-first with children sorted by slot.
    fn module(
        &mut self,
        node: &MarkedYaml,
        parent: Option<usize>,
        parent_slot: u8,
        parent_path: &str,
    ) -> Result<(), BodyError> {
        let line = node.span.start.line();
        let id_for_error = mapping_get(node, "id").and_then(scalar_text);
        let path = match (&id_for_error, parent) {
            (Some(id), None) => id.clone(),
            (Some(id), Some(_)) => format!("{parent_path}/{parent_slot}:{id}"),
            (None, _) => format!("{parent_path}/{parent_slot}:?"),
        };
        let err = |kind, line| BodyError {
            source_name: self.source_name.to_string(),
            module: id_for_error.clone(),
            path: Some(path.clone()),
            line: Some(line),
            index: None,
            kind,
        };
        let YamlData::Mapping(map) = &node.data else {
            return Err(err(bad("module", "a mapping", node), line));
        };
        for (key, _) in map.iter() {
            let name = scalar_text(key).unwrap_or_default();
            if !MODULE_KEYS.contains(&name.as_str()) {
                return Err(err(
                    BodyErrorKind::BadField {
                        field: name,
                        expected: format!("one of the keys {}", MODULE_KEYS.join(", ")),
                        found: "an unknown key".into(),
                    },
                    key.span.start.line(),
                ));
            }
        }
        let id = id_for_error
            .clone()
            .ok_or_else(|| err(BodyErrorKind::MissingField("id".into()), line))?;
        let type_node = mapping_get(node, "type")
            .ok_or_else(|| err(BodyErrorKind::MissingField("type".into()), line))?;
        let kind = match scalar_text(type_node).as_deref() {
            Some("Core" | "CoreComponent") => ModuleKind::Core,
            Some("FixedBrick") => ModuleKind::FixedBrick,
            Some("ActiveHinge") => ModuleKind::ActiveHinge,
            Some(other) => {
                return Err(err(
                    BodyErrorKind::UnknownType(other.into()),
                    type_node.span.start.line(),
                ));
            }
            None => {
                return Err(err(
                    bad("type", "a module type name", type_node),
                    type_node.span.start.line(),
                ));
            }
        };
        let orientation_deg = match mapping_get(node, "orientation") {
            None => 0,
            Some(o) => orientation(o).map_err(|k| err(k, o.span.start.line()))?,
        };
        let slot = match mapping_get(node, "slot") {
            None => 0,
            Some(s) => slot_number(s, kind).map_err(|k| err(k, s.span.start.line()))?,
        };

        let index = self.modules.len();
        self.modules.push(Module { id, kind, parent, parent_slot, slot, orientation_deg });
        self.lines.push(line);

        let mut children: Vec<(u8, &MarkedYaml)> = Vec::new();
        match mapping_get(node, "children").map(|c| &c.data) {
            None | Some(YamlData::Value(Scalar::Null)) => {}
            Some(YamlData::Mapping(kids)) => {
                for (key, child) in kids.iter() {
                    let s = slot_number(key, kind).map_err(|k| err(k, key.span.start.line()))?;
                    children.push((s, child));
                }
            }
            Some(_) => {
                let c = mapping_get(node, "children").expect("matched above");
                return Err(err(
                    bad("children", "a mapping from slot to module", c),
                    c.span.start.line(),
                ));
            }
        }
        children.sort_by_key(|&(s, _)| s);
        for (s, child) in children {
            self.module(child, Some(index), s, &path)?;
        }
        Ok(())
    }
}

fn mapping_get<'a, 'b>(node: &'a MarkedYaml<'b>, key: &str) -> Option<&'a MarkedYaml<'b>> {
    node.data.as_mapping_get(key)
}

/// The text of a scalar (ids may be written as numbers).
fn scalar_text(node: &MarkedYaml) -> Option<String> {
    match &node.data {
        YamlData::Value(Scalar::String(s)) => Some(s.to_string()),
        YamlData::Value(Scalar::Integer(i)) => Some(i.to_string()),
        YamlData::Value(Scalar::FloatingPoint(f)) => Some(f.to_string()),
        YamlData::Value(Scalar::Boolean(b)) => Some(b.to_string()),
        _ => None,
    }
}

fn describe(node: &MarkedYaml) -> String {
    match &node.data {
        YamlData::Mapping(_) => "a mapping".into(),
        YamlData::Sequence(_) => "a list".into(),
        YamlData::Value(Scalar::Null) => "nothing".into(),
        _ => match scalar_text(node) {
            Some(t) => format!("`{t}`"),
            None => "an unsupported YAML node".into(),
        },
    }
}

fn bad(field: &str, expected: &str, node: &MarkedYaml) -> BodyErrorKind {
    BodyErrorKind::BadField {
        field: field.into(),
        expected: expected.into(),
        found: describe(node),
    }
}

fn number(node: &MarkedYaml) -> Option<f64> {
    match &node.data {
        YamlData::Value(Scalar::Integer(i)) => Some(*i as f64),
        YamlData::Value(Scalar::FloatingPoint(f)) => Some(f.into_inner()),
        YamlData::Value(Scalar::String(s)) => s.trim().parse().ok(),
        _ => None,
    }
}

/// Degrees, a whole multiple of 90, normalised into [0, 360).
fn orientation(node: &MarkedYaml) -> Result<u16, BodyErrorKind> {
    let bad_orientation =
        || BodyErrorKind::BadOrientation(scalar_text(node).unwrap_or_else(|| describe(node)));
    let deg = number(node).filter(|d| d.is_finite()).ok_or_else(bad_orientation)?;
    if deg % 90.0 != 0.0 {
        return Err(bad_orientation());
    }
    Ok(deg.rem_euclid(360.0) as u16)
}

fn slot_number(node: &MarkedYaml, of: ModuleKind) -> Result<u8, BodyErrorKind> {
    let n = number(node)
        .filter(|n| n.fract() == 0.0)
        .ok_or_else(|| bad("slot", "a whole slot number", node))?;
    if n < 0.0 || n >= of.slot_count() as f64 {
        return Err(BodyErrorKind::SlotOutOfRange { slot: n as i64, of });
    }
    Ok(n as u8)
}
