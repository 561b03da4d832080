//! What a body looks like, in numbers (Miras et al.'s morphological descriptors), from its
//! modules' cells on the top-down grid.

use super::tree::Node;
use protocol::Layout;
use serde::Serialize;

/// A body's descriptors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Descriptors {
    /// Modules, the core included.
    pub modules: usize,
    pub hinges: usize,
    /// Branches leaving the core: its occupied slots.
    pub limbs: usize,
    /// Modules with nothing attached to them (the ends of the limbs).
    pub extremities: usize,
    /// The share of the grid cells, off an axis through the core, whose mirror image across
    /// that axis is occupied too; the larger over the two axes (1 for a body all on one axis).
    pub symmetry: f64,
    /// Modules over the cells of their bounding rectangle.
    pub coverage: f64,
    /// The bounding rectangle's short side over its long side.
    pub proportion: f64,
}

impl Descriptors {
    pub fn of(tree: &Node, layout: &Layout) -> Descriptors {
        let cells: std::collections::HashSet<[i32; 2]> =
            layout.modules.iter().map(|m| m.grid).collect();
        let (xs, ys) = (cells.iter().map(|c| c[0]), cells.iter().map(|c| c[1]));
        let width = (xs.clone().max().unwrap_or(0) - xs.min().unwrap_or(0) + 1) as f64;
        let height = (ys.clone().max().unwrap_or(0) - ys.min().unwrap_or(0) + 1) as f64;
        let mirrored = |mirror: fn([i32; 2]) -> [i32; 2], on_axis: fn([i32; 2]) -> bool| {
            let off: Vec<&[i32; 2]> = cells.iter().filter(|&&c| !on_axis(c)).collect();
            if off.is_empty() {
                1.0
            } else {
                off.iter().filter(|&&&c| cells.contains(&mirror(c))).count() as f64
                    / off.len() as f64
            }
        };
        let across_x = mirrored(|[x, y]| [x, -y], |c| c[1] == 0);
        let across_y = mirrored(|[x, y]| [-x, y], |c| c[0] == 0);
        Descriptors {
            modules: tree.size(),
            hinges: tree.hinges(),
            limbs: tree.children.len(),
            extremities: tree
                .paths()
                .iter()
                .skip(1)
                .filter(|p| tree.get(p).is_some_and(|n| n.children.is_empty()))
                .count(),
            symmetry: across_x.max(across_y),
            coverage: cells.len() as f64 / (width * height),
            proportion: width.min(height) / width.max(height),
        }
    }

    /// The share of modules that are hinges.
    pub fn hinge_share(&self) -> f64 {
        self.hinges as f64 / self.modules as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{Geometry, ModuleKind};

    fn of(robot: &str) -> Descriptors {
        let body = protocol::robot_file::builtin(robot).unwrap();
        let layout = Layout::new(&body, &Geometry::default(), Default::default()).unwrap();
        Descriptors::of(&Node::of_body(&body), &layout)
    }

    #[test]
    fn the_spider_is_symmetric_with_four_limbs() {
        let d = of("spider9");
        assert_eq!((d.modules, d.hinges, d.limbs, d.extremities), (17, 8, 4, 4));
        assert_eq!(d.symmetry, 1.0);
        assert_eq!(d.proportion, 1.0);
        // A plus of arm 4 in a 9 × 9 square.
        assert_eq!(d.coverage, 17.0 / 81.0);
    }

    #[test]
    fn a_hinge_in_a_line_is_symmetric_and_covers_its_rectangle() {
        let mut tree = Node::leaf(ModuleKind::Core, 0);
        tree.attach(&[], 2, Node::leaf(ModuleKind::ActiveHinge, 0));
        let body = tree.to_body("t");
        let layout = Layout::new(&body, &Geometry::default(), Default::default()).unwrap();
        let d = Descriptors::of(&tree, &layout);
        assert_eq!(
            (d.modules, d.limbs, d.extremities, d.coverage, d.proportion, d.symmetry),
            (2, 1, 1, 1.0, 0.5, 1.0)
        );
    }
}
