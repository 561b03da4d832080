//! The messages between coordinator and workers, as they travel on Zenoh.
//!
//! Every message is postcard: a header (protocol version, message kind) and then the
//! message. A receiver checks the header before it decodes anything else, so a message from
//! another version is refused with an error that says which version it was, not decoded into
//! nonsense. Nothing here panics on bad bytes.

use crate::evaluation::{EvaluationRequest, EvaluationResult};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The version of the messages below. Bump it whenever any type inside them changes
/// (`EvaluationRequest` and everything it holds included).
/// 2: the sim profile gained `cpg.couplings`, the coupling rule.
/// 3: the worker token carries the build's fingerprint (`keys::worker_token`); the
///    [`Probe`] message.
pub const PROTOCOL_VERSION: u16 = 3;

/// Which message a payload holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MessageKind {
    Job,
    JobResult,
    Probe,
}

/// Which evaluation a job is: the ids let a result be told from any other, and the attempt
/// number tells re-issues apart.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct JobId {
    /// The experiment (suite or single-run folder) the run belongs to.
    pub experiment: String,
    /// The run, e.g. `spider9_t0_s1`.
    pub run: String,
    pub generation: u32,
    pub individual: u32,
    /// 0 for the first dispatch, then one more for every re-issue.
    pub attempt: u32,
}

impl std::fmt::Display for JobId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}/{} g{} i{} attempt {}",
            self.experiment, self.run, self.generation, self.individual, self.attempt
        )
    }
}

/// One evaluation sent to a worker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Job {
    pub id: JobId,
    /// Body, CPG parameters, target and sim profile: all the worker needs.
    pub request: EvaluationRequest,
}

/// A worker's answer to a [`Job`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JobResult {
    pub id: JobId,
    /// The trajectory, every fitness component, and valid or invalid with the reason.
    pub result: EvaluationResult,
    /// Which worker computed it (its name, then its Zenoh id).
    pub worker: String,
    /// Wall-clock and CPU seconds the worker spent on the evaluation.
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
}

/// Asks a worker whether it takes work: it answers with a probe of its own once it has a
/// free slot. A coordinator probes a worker whose job passed its deadline, to give it work
/// again once it answers (a process paused for a while, say) rather than only after it
/// reconnects.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Probe;

/// Why a payload was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum WireError {
    #[error("the message is from protocol version {found}, this program speaks version {expected}")]
    Version { found: u16, expected: u16 },
    #[error("expected a {expected:?} message, got a {found:?} message")]
    Kind { found: MessageKind, expected: MessageKind },
    #[error("the {len} bytes are not a dirloco message: {reason}")]
    Malformed { len: usize, reason: String },
    #[error("cannot encode the message: {0}")]
    Encode(String),
}

/// The typed messages, each with its kind.
pub trait Message: Serialize + DeserializeOwned {
    const KIND: MessageKind;
}

impl Message for Job {
    const KIND: MessageKind = MessageKind::Job;
}

impl Message for JobResult {
    const KIND: MessageKind = MessageKind::JobResult;
}

impl Message for Probe {
    const KIND: MessageKind = MessageKind::Probe;
}

/// The kind of a message, after checking its version; the message itself is not decoded.
pub fn kind(bytes: &[u8]) -> Result<MessageKind, WireError> {
    header(bytes).map(|(kind, _)| kind)
}

/// The kind of a message and the bytes after its header, once the version is checked.
fn header(bytes: &[u8]) -> Result<(MessageKind, &[u8]), WireError> {
    let malformed =
        |e: postcard::Error| WireError::Malformed { len: bytes.len(), reason: e.to_string() };
    let (version, rest) = postcard::take_from_bytes::<u16>(bytes).map_err(malformed)?;
    if version != PROTOCOL_VERSION {
        return Err(WireError::Version { found: version, expected: PROTOCOL_VERSION });
    }
    postcard::take_from_bytes::<MessageKind>(rest).map_err(malformed)
}

/// Encodes a message with its header.
pub fn encode<M: Message>(message: &M) -> Result<Vec<u8>, WireError> {
    postcard::to_stdvec(&(PROTOCOL_VERSION, M::KIND, message))
        .map_err(|e| WireError::Encode(e.to_string()))
}

/// Decodes a message, checking the version and the kind first.
pub fn decode<M: Message>(bytes: &[u8]) -> Result<M, WireError> {
    let malformed =
        |e: postcard::Error| WireError::Malformed { len: bytes.len(), reason: e.to_string() };
    let (kind, rest) = header(bytes)?;
    if kind != M::KIND {
        return Err(WireError::Kind { found: kind, expected: M::KIND });
    }
    let (message, rest) = postcard::take_from_bytes::<M>(rest).map_err(malformed)?;
    if !rest.is_empty() {
        return Err(WireError::Malformed {
            len: bytes.len(),
            reason: format!("{} bytes left after the message", rest.len()),
        });
    }
    Ok(message)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::{Sample, Validity};
    use crate::fitness::Fitness;
    use crate::profile::SimProfile;
    use crate::robot_file;

    fn job() -> Job {
        let body = robot_file::load("spider9").unwrap();
        let request = EvaluationRequest {
            controller: crate::controller::CpgParams {
                oscillators: Vec::new(),
                couplings: Vec::new(),
            },
            body,
            target_deg: -20.0,
            profile: SimProfile::default(),
        };
        let id = JobId {
            experiment: "e".into(),
            run: "spider9_t-20_s1".into(),
            generation: 3,
            individual: 7,
            attempt: 1,
        };
        Job { id, request }
    }

    fn result() -> JobResult {
        let f = Fitness {
            fitness: 0.5,
            delta: 0.1,
            dist_projection: 1.0,
            penalty: 0.2,
            length_tra: 1.5,
        };
        JobResult {
            id: job().id,
            result: EvaluationResult {
                trajectory: vec![Sample { t: 0.0, x: 1.0, y: -2.0, z: 0.03, heading: 0.5 }; 3],
                fitness: Some(f),
                validity: Validity::Valid,
                sim_seconds: 60.0,
            },
            worker: "host-1/abc".into(),
            wall_seconds: 0.3,
            cpu_seconds: 0.29,
        }
    }

    #[test]
    fn messages_round_trip() {
        let j = job();
        assert_eq!(decode::<Job>(&encode(&j).unwrap()).unwrap(), j);
        let r = result();
        assert_eq!(decode::<JobResult>(&encode(&r).unwrap()).unwrap(), r);
    }

    #[test]
    fn a_probe_is_its_own_kind() {
        let bytes = encode(&Probe).unwrap();
        assert_eq!(kind(&bytes), Ok(MessageKind::Probe));
        assert_eq!(decode::<Probe>(&bytes), Ok(Probe));
        assert!(matches!(decode::<Job>(&bytes), Err(WireError::Kind { .. })));
        assert_eq!(kind(&encode(&job()).unwrap()), Ok(MessageKind::Job));
    }

    #[test]
    fn another_version_is_refused_by_name() {
        let mut bytes = encode(&job()).unwrap();
        bytes[0] = 9; // the version is the first (varint) byte
        assert_eq!(
            decode::<Job>(&bytes),
            Err(WireError::Version { found: 9, expected: PROTOCOL_VERSION })
        );
    }

    #[test]
    fn a_result_is_not_taken_for_a_job() {
        let bytes = encode(&result()).unwrap();
        assert!(matches!(decode::<Job>(&bytes), Err(WireError::Kind { .. })));
    }

    #[test]
    fn garbage_is_an_error_never_a_panic() {
        let good = encode(&result()).unwrap();
        // Every truncation, a trailing byte, and pseudo-random bytes.
        for n in 0..good.len() {
            assert!(decode::<JobResult>(&good[..n]).is_err(), "truncated to {n}");
        }
        let mut long = good.clone();
        long.push(0);
        assert!(matches!(decode::<JobResult>(&long), Err(WireError::Malformed { .. })));
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for len in [0usize, 1, 2, 5, 64, 1000] {
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            // Raw, and behind a valid header so the message decoder itself sees garbage.
            for header in [&[][..], &[PROTOCOL_VERSION as u8, 0], &[PROTOCOL_VERSION as u8, 1]] {
                let bytes = [header, &bytes].concat();
                let _ = decode::<Job>(&bytes);
                let _ = decode::<JobResult>(&bytes);
            }
        }
    }
}
