//! Bad input, 10⁵ times each: random bytes and mutations of valid inputs fed to the wire
//! decoder, the Revolve parser, the robot-file parser, the controller-file parser and the
//! suite-file reader. None may panic, and every refusal must say what was refused (for files:
//! name the file).

use proptest::prelude::*;
use protocol::Layout;
use protocol::wire::{self, Job, JobId, JobResult, Probe};
use protocol::{EvaluationRequest, EvaluationResult, Fitness, Sample, SimProfile, Validity};
use runs::suite::SuiteConfig;

const CASES: u32 = 100_000;

/// Byte edits: (position, byte, 0 replace / 1 insert / 2 delete).
fn edits() -> impl Strategy<Value = Vec<(usize, u8, u8)>> {
    prop::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 1..8)
}

fn mutate(valid: &[u8], edits: &[(usize, u8, u8)]) -> Vec<u8> {
    let mut v = valid.to_vec();
    for &(at, byte, op) in edits {
        match op {
            0 if !v.is_empty() => {
                let i = at % v.len();
                v[i] = byte;
            }
            1 => {
                let i = at % (v.len() + 1);
                v.insert(i, byte);
            }
            2 if !v.is_empty() => {
                let i = at % v.len();
                v.remove(i);
            }
            _ => {}
        }
    }
    v
}

/// A valid input, mutated, or bytes of no form at all.
fn input(valid: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        edits().prop_map(move |e| mutate(&valid, &e)),
        prop::collection::vec(any::<u8>(), 0..600)
    ]
}

fn job() -> Job {
    let body = protocol::robot_file::load("spider9").unwrap();
    // The decoder checks form, not sense: an empty controller will do.
    let controller = protocol::CpgParams { oscillators: Vec::new(), couplings: Vec::new() };
    let id = JobId {
        experiment: "e".into(),
        run: "spider9_t20_s1".into(),
        generation: 2,
        individual: 3,
        attempt: 0,
    };
    Job {
        id,
        request: EvaluationRequest {
            body,
            controller,
            target_deg: 20.0,
            profile: SimProfile::default(),
        },
    }
}

fn result() -> JobResult {
    let f =
        Fitness { fitness: 0.5, delta: 0.1, dist_projection: 1.0, penalty: 0.2, length_tra: 1.5 };
    let trajectory = vec![Sample { t: 0.0, x: 1.0, y: -2.0, z: 0.03, heading: 0.5 }; 20];
    JobResult {
        id: job().id,
        result: EvaluationResult {
            trajectory,
            fitness: Some(f),
            validity: Validity::Valid,
            sim_seconds: 60.0,
        },
        worker: "host-1/abc".into(),
        wall_seconds: 0.3,
        cpu_seconds: 0.29,
    }
}

fn config() -> ProptestConfig {
    ProptestConfig { cases: CASES, failure_persistence: None, ..ProptestConfig::default() }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn the_wire_decoder_refuses_garbage_clearly(bytes in prop_oneof![
        input(wire::encode(&job()).unwrap()),
        input(wire::encode(&result()).unwrap()),
        input(wire::encode(&Probe).unwrap()),
    ]) {
        for error in [wire::decode::<Job>(&bytes).err(), wire::decode::<JobResult>(&bytes).err(), wire::decode::<Probe>(&bytes).err()].into_iter().flatten() {
            // Each refusal says what it found: the versions, the kinds, or the bytes' count.
            let text = error.to_string();
            match &error {
                wire::WireError::Version { found, expected } => prop_assert!(found != expected && text.contains(&format!("version {found}")) && text.contains(&format!("version {expected}")), "{}", text),
                wire::WireError::Kind { found, expected } => prop_assert!(found != expected && text.contains(&format!("{expected:?}")) && text.contains(&format!("{found:?}")), "{}", text),
                wire::WireError::Malformed { len, .. } => prop_assert!(*len == bytes.len() && text.contains(&format!("the {len} bytes")), "{}", text),
                wire::WireError::Encode(_) => prop_assert!(false, "decoding refused with an encoding error: {}", text),
            }
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn the_revolve_parser_refuses_bad_files_clearly(bytes in input(std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../protocol/tests/data/revolve/spider9.yaml")).unwrap())) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = protocol::revolve::parse(&text, "fuzzed.yaml", "fuzzed") {
            let message = e.to_string();
            prop_assert!(message.contains("fuzzed.yaml"), "the refusal does not name the file: {}", message);
        }
    }

    #[test]
    fn the_robot_file_parser_refuses_bad_files_clearly(bytes in input(protocol::robot_file::to_json(&protocol::robot_file::load("gecko7").unwrap()).into_bytes())) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = protocol::robot_file::parse(&text, "fuzzed.json") {
            let message = e.to_string();
            prop_assert!(message.contains("fuzzed.json"), "the refusal does not name the file: {}", message);
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn controller_files_are_refused_clearly(bytes in input({
        let body = protocol::robot_file::load("gecko7").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        serde_json::to_vec(&sim::controller::random(&body, &layout, 1)).unwrap()
    })) {
        let body = protocol::robot_file::load("gecko7").unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = sim::controller::parse(&text, "fuzzed.json", &body, &layout) {
            let message = format!("{e:#}");
            prop_assert!(message.contains("fuzzed.json"), "the refusal does not name the file: {}", message);
        }
    }

    #[test]
    fn suite_files_are_refused_clearly(bytes in input(include_bytes!("../../experiments/paper.toml").to_vec())) {
        let text = String::from_utf8_lossy(&bytes);
        match SuiteConfig::parse(&text, "fuzzed.toml") {
            Err(e) => {
                let message = format!("{e:#}");
                prop_assert!(message.contains("fuzzed.toml"), "the refusal does not name the file: {}", message);
            }
            // What reads must still be checked without a panic, and a refusal say something.
            Ok(suite) => {
                if let Err(e) = suite.validate() {
                    // The refusal names the part of the suite it refuses: the grid, the
                    // experiment config, or a section of the sim profile.
                    let message = format!("{e:#}");
                    let profile = toml::Value::try_from(SimProfile::default()).unwrap();
                    let sections: Vec<&String> = profile.as_table().unwrap().keys().collect();
                    prop_assert!(
                        message.contains("suite") || message.contains("the experiment config") || sections.iter().any(|s| message.contains(s.as_str())),
                        "the refusal names no part of the suite: {}", message
                    );
                }
            }
        }
    }
}
