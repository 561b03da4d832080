//! The two coupling rules (docs/couplings.md): equal on the nine test robots, different where
//! branches meet on the grid, and right on hinges attached by their tail slot and bricks
//! attached by a side slot.

use protocol::layout::Layout;
use protocol::{Body, CouplingRule, Geometry, revolve, robot_file};

fn couplings(body: &Body, rule: CouplingRule) -> Vec<[String; 2]> {
    let layout = Layout::new(body, &Geometry::default(), rule).unwrap();
    assert_eq!(layout.rule, rule);
    let id = |i: usize| body.modules[i].id.clone();
    layout.couplings.iter().map(|&(a, b)| [id(a), id(b)]).collect()
}

fn grid(body: &Body, id: &str) -> [i32; 2] {
    let layout = Layout::new(body, &Geometry::default(), CouplingRule::CommonModule).unwrap();
    layout.modules[body.modules.iter().position(|m| m.id == id).unwrap()].grid
}

fn pairs(list: &[[&str; 2]]) -> Vec<[String; 2]> {
    list.iter().map(|[a, b]| [a.to_string(), b.to_string()]).collect()
}

#[test]
fn the_nine_robots_have_the_same_couplings_under_both_rules() {
    let counts = [
        ("spider9", 10),
        ("spider13", 14),
        ("spider17", 18),
        ("gecko7", 7),
        ("gecko12", 12),
        ("gecko17", 17),
        ("babyA", 8),
        ("babyB", 12),
        ("babyC", 16),
    ];
    for (name, n) in counts {
        let body = robot_file::builtin(name).unwrap();
        let common = couplings(&body, CouplingRule::CommonModule);
        assert_eq!(common.len(), n, "{name}");
        assert_eq!(common, couplings(&body, CouplingRule::GridDistance2), "{name}");
    }
}

/// Core, with brick B2 above it (+y) and B1 to its right (+x). B2's hinge HB sits left of B2,
/// at (−1, 1); B1's hinge HA turns up from B1 to (1, 1), beside B2. HA and HB are two cells
/// apart on the grid, on branches that share no module but the core, which is a neighbour of
/// neither.
const MEET: &str = "\
body:
  id: Core
  type: Core
  children:
    2:
      id: B1
      type: FixedBrick
      children:
        3:
          id: HA
          type: ActiveHinge
    1:
      id: B2
      type: FixedBrick
      children:
        3:
          id: HB
          type: ActiveHinge
";

#[test]
fn branches_that_meet_on_the_grid_are_coupled_by_the_grid_rule_only() {
    let body = revolve::parse(MEET, "meet.yaml", "meet").unwrap();
    assert_eq!(
        (grid(&body, "HA"), grid(&body, "HB"), grid(&body, "B2")),
        ([1, 1], [-1, 1], [0, 1])
    );
    assert_eq!(couplings(&body, CouplingRule::CommonModule), pairs(&[]));
    assert_eq!(couplings(&body, CouplingRule::GridDistance2), pairs(&[["HB", "HA"]]));
}

/// A hinge H0 attached to the core by its tail slot (`slot: 1`); on its head, brick B attached
/// by a side slot (`slot: 2`); on B, two sibling hinges H1 and H2; on H2's tail, H3.
const SIBLINGS: &str = "\
body:
  id: Core
  type: Core
  children:
    0:
      id: H0
      type: ActiveHinge
      slot: 1
      children:
        0:
          id: B
          type: FixedBrick
          slot: 2
          children:
            1:
              id: H1
              type: ActiveHinge
            3:
              id: H2
              type: ActiveHinge
              orientation: 90
              children:
                1:
                  id: H3
                  type: ActiveHinge
";

#[test]
fn sibling_hinges_and_tail_and_side_slots_are_coupled_through_their_common_module() {
    let body = revolve::parse(SIBLINGS, "siblings.yaml", "siblings").unwrap();
    // H0 hangs below the core; B below H0, turned by its side slot, so that its slot 1 faces
    // left (H1) and its slot 3 down (H2, then H3).
    let cells: Vec<[i32; 2]> =
        ["H0", "B", "H1", "H2", "H3"].iter().map(|id| grid(&body, id)).collect();
    assert_eq!(cells, [[0, -1], [0, -2], [-1, -2], [0, -3], [0, -4]]);
    // B's neighbours are H0 (its parent), H1 and H2 (its children): every pair of them. H3
    // shares its only neighbour, H2, with no other hinge; H2 and H3 are neighbours, not
    // neighbours of a common module.
    let expected = pairs(&[["H0", "H1"], ["H0", "H2"], ["H1", "H2"]]);
    assert_eq!(couplings(&body, CouplingRule::CommonModule), expected);
    assert_eq!(couplings(&body, CouplingRule::GridDistance2), expected);
}

#[test]
fn the_common_module_rule_never_couples_what_the_grid_rule_leaves_apart() {
    // Two neighbours of one module sit in two of its four adjacent cells: always two apart.
    for name in robot_file::builtin_names() {
        let body = robot_file::builtin(name).unwrap();
        let grid_pairs = couplings(&body, CouplingRule::GridDistance2);
        assert!(
            couplings(&body, CouplingRule::CommonModule).iter().all(|p| grid_pairs.contains(p)),
            "{name}"
        );
    }
    for (text, name) in [(MEET, "meet"), (SIBLINGS, "siblings")] {
        let body = revolve::parse(text, "t.yaml", name).unwrap();
        let grid_pairs = couplings(&body, CouplingRule::GridDistance2);
        assert!(
            couplings(&body, CouplingRule::CommonModule).iter().all(|p| grid_pairs.contains(p)),
            "{name}"
        );
    }
}

#[test]
fn rules_are_named_as_in_config_files() {
    for rule in CouplingRule::ALL {
        assert_eq!(rule.name().parse::<CouplingRule>().unwrap(), rule);
    }
    assert!("grid".parse::<CouplingRule>().unwrap_err().contains("common-module"));
}
