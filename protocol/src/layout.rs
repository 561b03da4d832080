//! Where every module of a body sits at rest (MODEL.md §2): poses in the robot frame, hinge
//! joints, the top-down module grid, and the coupled hinge pairs of the CPG.
//!
//! Orientations are whole quarter turns, so every rotation is a signed permutation matrix and
//! is computed exactly; positions are exact up to the rounding of the module dimensions.

use crate::body::{Body, BodyError, BodyErrorKind, ModuleKind};
use serde::{Deserialize, Serialize};

/// A point or direction in metres, robot frame (core at the origin, z up).
pub type Vec3 = [f64; 3];
/// A rotation matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// Module dimensions and masses (MODEL.md §2, the 2019 version of the original simulator).
/// Hinge distances are measured along the hinge from its slot-0 face.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// Core box x, y, z (m). Default 0.089 × 0.089 × 0.045.
    pub core_size: Vec3,
    /// Core mass (kg). Default 0.090.
    pub core_mass: f64,
    /// Distance from the core's centre to its slot faces (m). Default 0.0445.
    pub core_slot_offset: f64,
    /// Brick box (m). Default 0.041 × 0.041 × 0.0355.
    pub brick_size: Vec3,
    /// Brick mass (kg). Default 0.0102.
    pub brick_mass: f64,
    /// Distance from a brick's centre to its slot faces (m). Default 0.019: neighbours overlap it by 1.5 mm.
    pub brick_slot_offset: f64,
    /// Hinge frame box (slot-0 side), along-hinge × along-axis × tangent (m). Default 0.022 × 0.03575 × 0.010.
    pub hinge_frame_size: Vec3,
    /// Hinge frame mass (kg). Default 0.0017.
    pub hinge_frame_mass: f64,
    /// Hinge frame centre from the slot-0 face (m). Default 0.011.
    pub hinge_frame_center: f64,
    /// Hinge servo box (slot-1 side; turns about the joint) (m). Default 0.0245 × 0.02575 × 0.015.
    pub hinge_servo_size: Vec3,
    /// Hinge servo mass (kg). Default 0.009.
    pub hinge_servo_mass: f64,
    /// Hinge servo centre from the slot-0 face (m). Default 0.026525.
    pub hinge_servo_center: f64,
    /// Joint anchor from the slot-0 face (m). Default 0.01565.
    pub hinge_joint: f64,
    /// Slot-1 face from the slot-0 face (m). Default 0.038775.
    pub hinge_length: f64,
}

impl Default for Geometry {
    fn default() -> Self {
        Geometry {
            core_size: [0.089, 0.089, 0.045],
            core_mass: 0.090,
            core_slot_offset: 0.0445,
            brick_size: [0.041, 0.041, 0.0355],
            brick_mass: 0.0102,
            brick_slot_offset: 0.019,
            hinge_frame_size: [0.022, 0.03575, 0.010],
            hinge_frame_mass: 0.0017,
            hinge_frame_center: 0.011,
            hinge_servo_size: [0.0245, 0.02575, 0.015],
            hinge_servo_mass: 0.009,
            hinge_servo_center: 0.026525,
            hinge_joint: 0.01565,
            hinge_length: 0.038775,
        }
    }
}

impl Geometry {
    /// A slot's point and outward normal in the module's local frame; every tangent is +z.
    /// A hinge's local origin is its slot-0 face; a core's or brick's is its centre.
    fn slot(&self, kind: ModuleKind, slot: u8) -> (Vec3, Vec3) {
        let h = match kind {
            ModuleKind::Core => self.core_slot_offset,
            ModuleKind::FixedBrick => self.brick_slot_offset,
            ModuleKind::ActiveHinge => {
                return match slot {
                    0 => ([0.0; 3], [-1.0, 0.0, 0.0]),
                    _ => ([self.hinge_length, 0.0, 0.0], [1.0, 0.0, 0.0]),
                };
            }
        };
        match slot {
            0 => ([0.0, -h, 0.0], [0.0, -1.0, 0.0]),
            1 => ([0.0, h, 0.0], [0.0, 1.0, 0.0]),
            2 => ([h, 0.0, 0.0], [1.0, 0.0, 0.0]),
            _ => ([-h, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        }
    }
}

/// A hinge's joint, in the robot frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// The point the two halves turn about (m).
    pub anchor: Vec3,
    /// The unit axis; a positive angle turns the slot-1 side right-handedly about it.
    pub axis: Vec3,
}

/// One module at rest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModuleLayout {
    /// The module's centre (m): the box centre of a core or brick, the midpoint between the
    /// slot faces of a hinge.
    pub position: Vec3,
    /// The module's local frame in the robot frame (local x, y, z are the columns).
    pub rotation: Mat3,
    /// The module's local origin: the centre of a core or brick, the slot-0 face of a hinge.
    pub origin: Vec3,
    /// The module's cell on the top-down module grid; the core is (0, 0).
    pub grid: [i32; 2],
    /// The hinge's joint; `None` for cores and bricks.
    pub joint: Option<Joint>,
}

/// Which hinge pairs of a body have coupled oscillators (docs/couplings.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CouplingRule {
    /// The paper's: both hinges are tree neighbours (parent or child) of one common module.
    #[default]
    CommonModule,
    /// Both hinges' cells on the top-down module grid are at Manhattan distance exactly 2
    /// (what sim profiles of version 1 used; equal to the paper's rule on the nine test robots,
    /// not on bodies that fold back or whose branches come close).
    GridDistance2,
}

impl CouplingRule {
    pub const ALL: [CouplingRule; 2] = [CouplingRule::CommonModule, CouplingRule::GridDistance2];

    /// The name in config files and output.
    pub fn name(self) -> &'static str {
        match self {
            CouplingRule::CommonModule => "common-module",
            CouplingRule::GridDistance2 => "grid-distance-2",
        }
    }
}

impl std::str::FromStr for CouplingRule {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        CouplingRule::ALL.into_iter().find(|r| r.name() == s).ok_or_else(|| {
            format!("{s:?} is not a coupling rule (common-module or grid-distance-2)")
        })
    }
}

/// A body's rest layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// One entry per module, in [`Body::modules`] order.
    pub modules: Vec<ModuleLayout>,
    /// Coupled hinge pairs as module indices `(a, b)` with `a < b`, sorted, by `rule`.
    pub couplings: Vec<(usize, usize)>,
    /// The rule that made `couplings`.
    pub rule: CouplingRule,
}

impl Layout {
    /// Lays out a validated body and couples its hinges by `rule`. Fails on bodies that leave
    /// the plane or put two modules in one grid cell.
    pub fn new(body: &Body, geometry: &Geometry, rule: CouplingRule) -> Result<Layout, BodyError> {
        Layout::build(body, geometry, rule)
    }

    fn build(body: &Body, geometry: &Geometry, rule: CouplingRule) -> Result<Layout, BodyError> {
        let mut modules: Vec<ModuleLayout> = Vec::with_capacity(body.modules.len());
        let mut cells = std::collections::HashMap::new();
        for (i, m) in body.modules.iter().enumerate() {
            let err = |kind| BodyError {
                source_name: body.name.clone(),
                module: Some(m.id.clone()),
                path: Some(body.path_of(i)),
                line: None,
                index: Some(i),
                kind,
            };
            let (rotation, origin, grid) = match m.parent {
                None => (IDENTITY, [0.0; 3], [0, 0]),
                Some(p) => {
                    let parent = &modules[p];
                    let (ps, pn) = geometry.slot(body.modules[p].kind, m.parent_slot);
                    let (cs, cn) = geometry.slot(m.kind, m.slot);
                    let tangent = [0.0, 0.0, 1.0];
                    // R_C·n_c = −R_P·n_s and R_C·(Rot(n_c, θ)·t_c) = R_P·t_s (MODEL.md §2).
                    let turned = mul_mv(&quarter_turn(cn, m.orientation_deg), tangent);
                    let from = columns(cn, turned, cross(cn, turned));
                    let n_world = scale(mul_mv(&parent.rotation, pn), -1.0);
                    let t_world = mul_mv(&parent.rotation, tangent);
                    let to = columns(n_world, t_world, cross(n_world, t_world));
                    let rotation = mul_mm(&to, &transpose(&from));
                    let slot_point = add(parent.origin, mul_mv(&parent.rotation, ps));
                    let origin = sub(slot_point, mul_mv(&rotation, cs));
                    let out = mul_mv(&parent.rotation, pn);
                    if out[2].abs() > 0.5 {
                        return Err(err(BodyErrorKind::NotPlanar));
                    }
                    let grid = [
                        parent.grid[0] + out[0].round() as i32,
                        parent.grid[1] + out[1].round() as i32,
                    ];
                    (rotation, origin, grid)
                }
            };
            if let Some(other) = cells.insert(grid, i) {
                return Err(err(BodyErrorKind::Overlap {
                    cell: grid,
                    other: body.modules[other].id.clone(),
                }));
            }
            let along = |d: f64| add(origin, mul_mv(&rotation, [d, 0.0, 0.0]));
            let (position, joint) = match m.kind {
                ModuleKind::ActiveHinge => (
                    along(geometry.hinge_length / 2.0),
                    Some(Joint {
                        anchor: along(geometry.hinge_joint),
                        axis: mul_mv(&rotation, [0.0, 1.0, 0.0]),
                    }),
                ),
                _ => (origin, None),
            };
            modules.push(ModuleLayout { position, rotation, origin, grid, joint });
        }
        let couplings = couplings(body, &modules, rule);
        Ok(Layout { modules, couplings, rule })
    }

    /// A point on hinge `index`, `distance` metres from its slot-0 face along the hinge.
    pub fn along_hinge(&self, index: usize, distance: f64) -> Vec3 {
        let m = &self.modules[index];
        add(m.origin, mul_mv(&m.rotation, [distance, 0.0, 0.0]))
    }
}

/// The hinge pairs `rule` couples, as sorted module index pairs `(a, b)`, `a < b`.
fn couplings(body: &Body, modules: &[ModuleLayout], rule: CouplingRule) -> Vec<(usize, usize)> {
    let is_hinge = |i: usize| body.modules[i].kind == ModuleKind::ActiveHinge;
    let mut pairs = Vec::new();
    match rule {
        CouplingRule::CommonModule => {
            // Every module's tree neighbours: its parent and its children.
            let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); body.modules.len()];
            for (i, m) in body.modules.iter().enumerate() {
                if let Some(p) = m.parent {
                    neighbours[i].push(p);
                    neighbours[p].push(i);
                }
            }
            for around in &neighbours {
                let hinges: Vec<usize> = around.iter().copied().filter(|&i| is_hinge(i)).collect();
                for (k, &a) in hinges.iter().enumerate() {
                    for &b in &hinges[k + 1..] {
                        pairs.push((a.min(b), a.max(b)));
                    }
                }
            }
        }
        CouplingRule::GridDistance2 => {
            let hinges = body.hinges();
            for (k, &a) in hinges.iter().enumerate() {
                for &b in &hinges[k + 1..] {
                    let (ga, gb) = (modules[a].grid, modules[b].grid);
                    if (ga[0] - gb[0]).abs() + (ga[1] - gb[1]).abs() == 2 {
                        pairs.push((a.min(b), a.max(b)));
                    }
                }
            }
        }
    }
    // Two hinges have at most one common neighbour in a tree, but sort and dedup regardless.
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// The identity rotation.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The right-handed rotation by `deg` (a multiple of 90) about the axis-aligned unit `n`,
/// with exact cosines and sines.
fn quarter_turn(n: Vec3, deg: u16) -> Mat3 {
    let (c, s) = match (deg / 90) % 4 {
        0 => (1.0, 0.0),
        1 => (0.0, 1.0),
        2 => (-1.0, 0.0),
        _ => (0.0, -1.0),
    };
    let mut r = [[0.0; 3]; 3];
    let skew = [[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = IDENTITY[i][j] * c + s * skew[i][j] + (1.0 - c) * n[i] * n[j];
        }
    }
    r
}

fn columns(a: Vec3, b: Vec3, c: Vec3) -> Mat3 {
    [[a[0], b[0], c[0]], [a[1], b[1], c[1]], [a[2], b[2], c[2]]]
}

fn transpose(m: &Mat3) -> Mat3 {
    columns(m[0], m[1], m[2])
}

/// Matrix times vector.
pub fn mul_mv(m: &Mat3, v: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

fn mul_mm(a: &Mat3, b: &Mat3) -> Mat3 {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j]))
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: Vec3, k: f64) -> Vec3 {
    a.map(|x| x * k)
}
