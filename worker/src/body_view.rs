//! What `worker body` prints: a body's layout as the documented JSON, or as a top view.

use protocol::layout::Layout;
use protocol::{Body, ModuleKind};
use serde::Serialize;

#[derive(Serialize)]
struct JointJson {
    anchor: [f64; 3],
    axis: [f64; 3],
}

#[derive(Serialize)]
struct ModuleJson<'a> {
    id: &'a str,
    #[serde(rename = "type")]
    kind: &'static str,
    parent: Option<&'a str>,
    slot: Option<u8>,
    position: [f64; 3],
    rotation: [[f64; 3]; 3],
    grid: [i32; 2],
    joint: Option<JointJson>,
}

#[derive(Serialize)]
struct BodyJson<'a> {
    robot: &'a str,
    modules: Vec<ModuleJson<'a>>,
    coupling_rule: &'static str,
    couplings: Vec<[&'a str; 2]>,
}

/// Cleans the −0.0 and 1e-18 noise of exact layouts so the JSON reads as the geometry does.
fn tidy(v: f64) -> f64 {
    let r = (v * 1e12).round() / 1e12;
    if r == 0.0 { 0.0 } else { r }
}

/// The layout as JSON: `{"robot", "modules": [{"id", "type", "parent", "slot", "position",
/// "rotation", "grid", "joint"}], "coupling_rule", "couplings": [[hinge_id, hinge_id], ...]}`. `slot` is the
/// slot on the parent; positions are metres in the robot frame.
pub fn to_json(body: &Body, layout: &Layout) -> String {
    let id = |i: usize| body.modules[i].id.as_str();
    let modules = body
        .modules
        .iter()
        .zip(&layout.modules)
        .map(|(m, l)| ModuleJson {
            id: &m.id,
            kind: m.kind.revolve_name(),
            parent: m.parent.map(id),
            slot: m.parent.map(|_| m.parent_slot),
            position: l.position.map(tidy),
            rotation: l.rotation.map(|r| r.map(tidy)),
            grid: l.grid,
            joint: l
                .joint
                .as_ref()
                .map(|j| JointJson { anchor: j.anchor.map(tidy), axis: j.axis.map(tidy) }),
        })
        .collect();
    let couplings = layout.couplings.iter().map(|&(a, b)| [id(a), id(b)]).collect();
    serde_json::to_string_pretty(&BodyJson {
        robot: &body.name,
        modules,
        coupling_rule: layout.rule.name(),
        couplings,
    })
    .expect("serialisable")
        + "\n"
}

/// A readable top view: the module grid (C core, B brick, hinges as `-` or `|` by the
/// direction of their axis, `o` for a vertical axis), then a table of modules.
pub fn top_view(body: &Body, layout: &Layout) -> String {
    let cells: Vec<[i32; 2]> = layout.modules.iter().map(|l| l.grid).collect();
    let (xmin, xmax) = (
        cells.iter().map(|c| c[0]).min().unwrap_or(0),
        cells.iter().map(|c| c[0]).max().unwrap_or(0),
    );
    let (ymin, ymax) = (
        cells.iter().map(|c| c[1]).min().unwrap_or(0),
        cells.iter().map(|c| c[1]).max().unwrap_or(0),
    );
    let mut out = format!(
        "{}: {} modules, {} hinges, {} couplings ({} rule). Top view, +x right, +y up; the robot faces -y (core slot 0).\n\n",
        body.name,
        body.modules.len(),
        body.hinges().len(),
        layout.couplings.len(),
        layout.rule.name()
    );
    for y in (ymin..=ymax).rev() {
        let row: String = (xmin..=xmax)
            .map(|x| match cells.iter().position(|&c| c == [x, y]) {
                None => " .".to_string(),
                Some(i) => {
                    let glyph = match (body.modules[i].kind, &layout.modules[i].joint) {
                        (ModuleKind::Core, _) => 'C',
                        (ModuleKind::FixedBrick, _) => 'B',
                        (ModuleKind::ActiveHinge, Some(j)) if j.axis[2].abs() > 0.5 => 'o',
                        (ModuleKind::ActiveHinge, Some(j)) if j.axis[0].abs() > 0.5 => '-',
                        (ModuleKind::ActiveHinge, _) => '|',
                    };
                    format!(" {glyph}")
                }
            })
            .collect();
        out.push_str(row.trim_end());
        out.push('\n');
    }
    out.push_str("\n  #  id                 type         grid      position (m)                 joint axis\n");
    for (i, (m, l)) in body.modules.iter().zip(&layout.modules).enumerate() {
        let axis = l.joint.as_ref().map_or(String::new(), |j| {
            let a = j.axis.map(tidy);
            format!("({:+.0}, {:+.0}, {:+.0})", a[0], a[1], a[2])
        });
        out.push_str(&format!(
            "{i:>3}  {:<18} {:<12} {:>4},{:<4} ({:+.4}, {:+.4}, {:+.4})  {axis}\n",
            m.id,
            m.kind.revolve_name(),
            l.grid[0],
            l.grid[1],
            tidy(l.position[0]),
            tidy(l.position[1]),
            tidy(l.position[2])
        ));
    }
    out.push_str(&format!("\nCouplings ({} rule):\n", layout.rule.name()));
    for &(a, b) in &layout.couplings {
        out.push_str(&format!("  {} <-> {}\n", body.modules[a].id, body.modules[b].id));
    }
    out
}
