//! The nine test robots: the original Revolve files against the built-in bodies, their
//! layout's check values, and the errors of malformed robot files.

use protocol::layout::Layout;
use protocol::{Body, BodyErrorKind, CouplingRule, Geometry, ModuleKind, revolve, robot_file};
use std::path::PathBuf;

/// The original robot files, shipped as test data (`tests/data/revolve/README.md`).
fn revolve_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/revolve")
}

fn layout(body: &Body) -> Layout {
    Layout::new(body, &Geometry::default(), CouplingRule::CommonModule).unwrap()
}

#[test]
fn every_revolve_file_equals_the_builtin_body_of_its_name() {
    let mut seen = Vec::new();
    for entry in std::fs::read_dir(revolve_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "yaml") {
            continue;
        }
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let from_file = robot_file::load(path.to_str().unwrap()).unwrap();
        let builtin =
            robot_file::builtin(&name).unwrap_or_else(|| panic!("no built-in robot `{name}`"));
        // Same tree, types, slots and orientations, module by module.
        assert_eq!(from_file, builtin, "{name}");
        seen.push(name);
    }
    seen.sort();
    let mut expected: Vec<String> =
        robot_file::builtin_names().iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(seen, expected, "one Revolve file per built-in robot");
}

#[test]
fn builtin_bodies_round_trip_through_the_project_format() {
    for name in robot_file::builtin_names() {
        let body = robot_file::builtin(name).unwrap();
        let text = robot_file::to_json(&body);
        assert_eq!(robot_file::parse(&text, name).unwrap(), body);
    }
}

#[test]
fn hinge_and_coupling_counts_match_the_model() {
    let hinges = [
        ("spider9", 8),
        ("spider13", 12),
        ("spider17", 16),
        ("gecko7", 6),
        ("gecko12", 11),
        ("gecko17", 16),
        ("babyA", 8),
        ("babyB", 10),
        ("babyC", 16),
    ];
    for (name, n) in hinges {
        assert_eq!(robot_file::builtin(name).unwrap().hinges().len(), n, "{name}");
    }
    for (name, n) in
        [("spider9", 10), ("gecko7", 7), ("babyA", 8), ("gecko12", 12), ("gecko17", 17)]
    {
        let body = robot_file::builtin(name).unwrap();
        let l = layout(&body);
        assert_eq!(l.couplings.len(), n, "{name}");
        // Each pair once, ordered, between hinges.
        for &(a, b) in &l.couplings {
            assert!(a < b);
            assert_eq!(body.modules[a].kind, ModuleKind::ActiveHinge);
            assert_eq!(body.modules[b].kind, ModuleKind::ActiveHinge);
        }
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn spider9_check_values() {
    let body = robot_file::builtin("spider9").unwrap();
    let l = layout(&body);
    let mut hips = 0;
    let mut knees = 0;
    for (i, m) in body.modules.iter().enumerate() {
        let ml = &l.modules[i];
        assert!(ml.position[2].abs() < 1e-12, "all centres in one plane");
        let parent_kind = m.parent.map(|p| body.modules[p].kind);
        match (m.kind, parent_kind) {
            (ModuleKind::ActiveHinge, Some(ModuleKind::Core)) => {
                let j = ml.joint.as_ref().unwrap();
                assert!((norm(j.anchor) - 0.0601).abs() < 1e-4, "hip at {}", norm(j.anchor));
                assert!((j.axis[2].abs() - 1.0).abs() < 1e-12, "hip axis vertical: {:?}", j.axis);
                hips += 1;
            }
            (ModuleKind::ActiveHinge, Some(ModuleKind::FixedBrick)) => {
                let j = ml.joint.as_ref().unwrap();
                assert!((norm(j.anchor) - 0.1369).abs() < 1e-4, "knee at {}", norm(j.anchor));
                assert!(j.axis[2].abs() < 1e-12, "knee axis horizontal: {:?}", j.axis);
                // Horizontal and across the leg, so it lifts the foot.
                let leg = ml.position;
                assert!((j.axis[0] * leg[0] + j.axis[1] * leg[1]).abs() < 1e-12);
                knees += 1;
            }
            (ModuleKind::FixedBrick, Some(_)) => {
                let d = norm(ml.position);
                assert!((d - 0.1023).abs() < 1e-4 || (d - 0.1791).abs() < 1e-4, "brick at {d}");
            }
            _ => {}
        }
    }
    assert_eq!((hips, knees), (4, 4));
    // Hips sit next to the core, feet four cells out.
    assert_eq!(l.modules[1].grid, [0, -1]);
    assert_eq!(l.modules[4].grid, [0, -4]);
}

#[test]
fn rotations_are_proper_and_orientation_accumulates() {
    for name in robot_file::builtin_names() {
        let body = robot_file::builtin(name).unwrap();
        for m in layout(&body).modules {
            let r = m.rotation;
            let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
                - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
                + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
            assert_eq!(det, 1.0, "{name}");
        }
    }
    // hinge 90 → brick −90: the brick is upright again (its z is world z).
    let body = robot_file::builtin("spider9").unwrap();
    let l = layout(&body);
    assert_eq!(
        [l.modules[2].rotation[0][2], l.modules[2].rotation[1][2], l.modules[2].rotation[2][2]],
        [0.0, 0.0, 1.0]
    );
}

fn parse_err(yaml: &str) -> protocol::BodyError {
    revolve::parse(yaml, "bad.yaml", "bad").unwrap_err()
}

const HEAD: &str = "body:\n  id: Core\n  type: Core\n  children:\n";

#[test]
fn malformed_files_name_the_file_the_module_and_the_problem() {
    let e = parse_err(&format!("{HEAD}    0:\n      id: Leg\n      type: TouchSensor\n"));
    assert!(matches!(e.kind, BodyErrorKind::UnknownType(ref t) if t == "TouchSensor"), "{e}");
    assert_eq!(e.module.as_deref(), Some("Leg"));
    let text = e.to_string();
    assert!(text.starts_with("bad.yaml:7: module `Leg` (at Core/0:Leg)"), "{text}");
    assert!(text.contains("TouchSensor"), "{text}");

    let e = parse_err(&format!("{HEAD}    4:\n      id: Leg\n      type: FixedBrick\n"));
    assert!(matches!(e.kind, BodyErrorKind::SlotOutOfRange { slot: 4, .. }), "{e}");
    assert_eq!(e.module.as_deref(), Some("Core"), "the core has no slot 4");

    let e = parse_err(&format!(
        "{HEAD}    0:\n      id: H\n      type: ActiveHinge\n      children:\n        0:\n          id: B\n          type: FixedBrick\n"
    ));
    assert!(matches!(e.kind, BodyErrorKind::SlotTaken { slot: 0, .. }), "{e}");
    assert_eq!(e.path.as_deref(), Some("Core/0:H/0:B"));

    let e = parse_err(&format!("{HEAD}    0:\n      id: Core\n      type: FixedBrick\n"));
    assert!(matches!(e.kind, BodyErrorKind::DuplicateId(_)), "{e}");

    let e = parse_err(&format!(
        "{HEAD}    0:\n      id: H\n      type: ActiveHinge\n      orientation: 45\n"
    ));
    assert!(matches!(e.kind, BodyErrorKind::BadOrientation(ref o) if o == "45"), "{e}");
    let e = parse_err(&format!(
        "{HEAD}    0:\n      id: H\n      type: ActiveHinge\n      orientation: left\n"
    ));
    assert!(matches!(e.kind, BodyErrorKind::BadOrientation(_)), "{e}");

    // Not a tree: children must be a mapping from slot to module.
    let e = parse_err(&format!("{HEAD}    - id: H\n      type: ActiveHinge\n"));
    assert!(e.to_string().contains("mapping"), "{e}");
    let e = parse_err(&format!(
        "{HEAD}    0:\n      id: A\n      type: FixedBrick\n    0:\n      id: B\n      type: FixedBrick\n"
    ));
    assert!(matches!(e.kind, BodyErrorKind::Yaml(_)), "a slot listed twice: {e}");

    let e = parse_err("body:\n  id: Core\n  type: Core\n  orientaton: 90\n");
    assert!(e.to_string().contains("orientaton"), "{e}");
    let e = parse_err("robot: {}\n");
    assert!(matches!(e.kind, BodyErrorKind::MissingField(ref f) if f == "body"), "{e}");
    let e = parse_err("body: [unclosed\n");
    assert!(matches!(e.kind, BodyErrorKind::Yaml(_)), "{e}");

    let e = parse_err(&format!("{HEAD}    0:\n      type: FixedBrick\n"));
    assert!(matches!(e.kind, BodyErrorKind::MissingField(ref f) if f == "id"), "{e}");
}

#[test]
fn bodies_that_overlap_or_leave_the_plane_are_refused() {
    // Turning the same way at every brick (always slot 2) closes a square onto the core.
    let body = revolve::parse(
        &format!(
            "{HEAD}    2:\n      id: A\n      type: FixedBrick\n      children:\n        2:\n          id: B\n          type: FixedBrick\n          children:\n            2:\n              id: C\n              type: FixedBrick\n              children:\n                2:\n                  id: D\n                  type: FixedBrick\n"
        ),
        "fold.yaml",
        "fold",
    )
    .unwrap();
    let e = Layout::new(&body, &Geometry::default(), CouplingRule::CommonModule).unwrap_err();
    assert!(matches!(e.kind, BodyErrorKind::Overlap { ref other, .. } if other == "Core"), "{e}");
    assert_eq!(e.module.as_deref(), Some("D"));

    // A brick turned 90° about its attachment has slots facing up and down.
    let body = revolve::parse(
        &format!("{HEAD}    0:\n      id: A\n      type: FixedBrick\n      orientation: 90\n      children:\n        2:\n          id: B\n          type: FixedBrick\n"),
        "up.yaml",
        "up",
    )
    .unwrap();
    let e = Layout::new(&body, &Geometry::default(), CouplingRule::CommonModule).unwrap_err();
    assert!(matches!(e.kind, BodyErrorKind::NotPlanar), "{e}");
    assert_eq!(e.module.as_deref(), Some("B"));
}

#[test]
fn a_robot_argument_is_a_name_or_a_file() {
    assert_eq!(robot_file::load("gecko7").unwrap().name, "gecko7");
    let from_path = robot_file::load(revolve_dir().join("babyB.yaml").to_str().unwrap()).unwrap();
    assert_eq!(from_path.name, "babyB");
    let e = robot_file::load("spider10").unwrap_err();
    assert!(e.to_string().contains("spider9"), "lists the built-in robots: {e}");
    // This project's JSON format is read from a .json path.
    let dir = std::env::temp_dir().join(format!("dirloco-robots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("mine.json");
    std::fs::write(&file, robot_file::to_json(&robot_file::builtin("spider13").unwrap())).unwrap();
    assert_eq!(
        robot_file::load(file.to_str().unwrap()).unwrap(),
        robot_file::builtin("spider13").unwrap()
    );
    std::fs::write(&file, "{\"format\": \"dirloco-body/1\", \"name\": \"x\", \"body\": {\"id\": \"Core\", \"type\": \"Wheel\"}}").unwrap();
    let e = robot_file::load(file.to_str().unwrap()).unwrap_err();
    assert!(e.to_string().contains("Wheel"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}
