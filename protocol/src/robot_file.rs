//! The project's own robot file format, the nine built-in robots, and resolving a ROBOT
//! argument (a built-in name or a file path).
//!
//! The format is JSON: `{"format": "dirloco-body/1", "name": ..., "body": MODULE}` where a
//! MODULE is `{"id", "type": "Core"|"FixedBrick"|"ActiveHinge", "slot"?, "orientation"?,
//! "children"?: {"<slot on this module>": MODULE, ...}}`. `slot` (the child's own slot used to
//! attach) and `orientation` (degrees, a multiple of 90) default to 0.

use crate::body::{Body, BodyError, BodyErrorKind, Module, ModuleKind};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The format tag written in every robot file.
pub const FORMAT: &str = "dirloco-body/1";

/// The nine test robots of the paper, in this project's format.
pub const BUILTIN: &[(&str, &str)] = &[
    ("spider9", include_str!("../robots/spider9.json")),
    ("spider13", include_str!("../robots/spider13.json")),
    ("spider17", include_str!("../robots/spider17.json")),
    ("gecko7", include_str!("../robots/gecko7.json")),
    ("gecko12", include_str!("../robots/gecko12.json")),
    ("gecko17", include_str!("../robots/gecko17.json")),
    ("babyA", include_str!("../robots/babyA.json")),
    ("babyB", include_str!("../robots/babyB.json")),
    ("babyC", include_str!("../robots/babyC.json")),
];

/// The names of the built-in robots.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// A built-in robot by name.
pub fn builtin(name: &str) -> Option<Body> {
    let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name)?;
    Some(parse(text, name).expect("built-in robot files are valid (tested)"))
}

/// Resolves a ROBOT argument: a built-in name, a `.json` file in this project's format, or any
/// other file in the Revolve YAML format.
pub fn load(robot: &str) -> Result<Body, BodyError> {
    if let Some(body) = builtin(robot) {
        return Ok(body);
    }
    let path = Path::new(robot);
    if !path.exists() {
        return Err(BodyError::whole(
            robot,
            BodyErrorKind::UnknownRobot(robot.into(), builtin_names().join(", ")),
        ));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| BodyError::whole(robot, BodyErrorKind::Io(e.to_string())))?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| robot.to_string());
    if path.extension().is_some_and(|e| e == "json") {
        let mut body = parse(&text, robot)?;
        if body.name.is_empty() {
            body.name = stem;
        }
        Ok(body)
    } else {
        crate::revolve::parse(&text, robot, &stem)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    format: String,
    name: String,
    body: TreeModule,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TreeModule {
    id: String,
    #[serde(rename = "type")]
    kind: ModuleKind,
    #[serde(default, skip_serializing_if = "is_zero_u8")]
    slot: u8,
    #[serde(default, skip_serializing_if = "is_zero_u16")]
    orientation: u16,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    children: BTreeMap<u8, TreeModule>,
}

fn is_zero_u8(v: &u8) -> bool {
    *v == 0
}
fn is_zero_u16(v: &u16) -> bool {
    *v == 0
}

/// Parses a robot file in this project's format.
pub fn parse(text: &str, source_name: &str) -> Result<Body, BodyError> {
    let file: RobotFile = serde_json::from_str(text).map_err(|e| BodyError {
        line: Some(e.line()),
        ..BodyError::whole(source_name, BodyErrorKind::Json(e.to_string()))
    })?;
    if file.format != FORMAT {
        return Err(BodyError::whole(
            source_name,
            BodyErrorKind::BadField {
                field: "format".into(),
                expected: format!("`{FORMAT}`"),
                found: format!("`{}`", file.format),
            },
        ));
    }
    let mut modules = Vec::new();
    flatten(file.body, None, 0, &mut modules);
    let body = Body { name: file.name, modules };
    body.validate().map_err(|mut e| {
        e.source_name = source_name.to_string();
        e
    })?;
    Ok(body)
}

fn flatten(node: TreeModule, parent: Option<usize>, parent_slot: u8, out: &mut Vec<Module>) {
    let index = out.len();
    out.push(Module {
        id: node.id,
        kind: node.kind,
        parent,
        parent_slot,
        slot: node.slot,
        orientation_deg: node.orientation,
    });
    for (slot, child) in node.children {
        flatten(child, Some(index), slot, out);
    }
}

/// Writes a body in this project's format (pretty JSON).
pub fn to_json(body: &Body) -> String {
    fn tree(body: &Body, i: usize) -> TreeModule {
        let m = &body.modules[i];
        let children = (0..body.modules.len())
            .filter(|&c| body.modules[c].parent == Some(i))
            .map(|c| (body.modules[c].parent_slot, tree(body, c)))
            .collect();
        TreeModule {
            id: m.id.clone(),
            kind: m.kind,
            slot: m.slot,
            orientation: m.orientation_deg,
            children,
        }
    }
    let file = RobotFile { format: FORMAT.into(), name: body.name.clone(), body: tree(body, 0) };
    serde_json::to_string_pretty(&file).expect("a body always serialises") + "\n"
}
