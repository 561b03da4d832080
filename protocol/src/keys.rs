//! The Zenoh key space. Everything lives under `dirloco/<cluster>/`, so two clusters on one
//! network never see each other's traffic.
//!
//! | key | what |
//! |---|---|
//! | `dirloco/<cluster>/workers/<zid>/<version>/<slots>/<fingerprint>` | a worker's liveliness token |
//! | `dirloco/<cluster>/evaluate/<zid>` | the worker's queryable: a [`Job`](crate::wire::Job) in, a [`JobResult`](crate::wire::JobResult) out |
//! | `dirloco/<cluster>/runs/<run>/generation` | each finished generation's summary, JSON |
//!
//! Tokens carry no payload, so the worker's protocol version, slot count and build
//! [`Fingerprint`] are in the key.

use crate::fingerprint::Fingerprint;

/// The cluster name used when none is given.
pub const DEFAULT_CLUSTER: &str = "default";

/// Checks that `name` can be one key chunk: non-empty, of letters, digits, `-`, `_` and `.`.
pub fn check_chunk(what: &str, name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err(format!("the {what} name is empty"));
    }
    match name.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))) {
        Some(c) => Err(format!(
            "the {what} name {name:?} contains {c:?}: use letters, digits, '-', '_' and '.'"
        )),
        None => Ok(()),
    }
}

/// Every worker token of a cluster (for a liveliness subscriber).
pub fn workers(cluster: &str) -> String {
    format!("dirloco/{cluster}/workers/**")
}

/// A worker's liveliness token.
pub fn worker_token(
    cluster: &str,
    zid: &str,
    version: u16,
    slots: usize,
    fingerprint: &Fingerprint,
) -> String {
    format!("dirloco/{cluster}/workers/{zid}/{version}/{slots}/{}", fingerprint.to_chunk())
}

/// What a worker token says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WorkerToken {
    pub zid: String,
    pub version: u16,
    pub slots: usize,
    /// None in the tokens of protocol version 2 and older, which had none.
    pub fingerprint: Option<Fingerprint>,
}

/// Reads a worker token's key; the error says what is wrong with it.
pub fn parse_worker_token(cluster: &str, key: &str) -> Result<WorkerToken, String> {
    let prefix = format!("dirloco/{cluster}/workers/");
    let rest = key.strip_prefix(&prefix).ok_or_else(|| format!("{key:?} is not under {prefix}"))?;
    let parts: Vec<&str> = rest.split('/').collect();
    let (zid, version, slots, fingerprint) = match parts[..] {
        [zid, version, slots] => (zid, version, slots, None),
        [zid, version, slots, fingerprint] => (zid, version, slots, Some(fingerprint)),
        _ => return Err(format!("{key:?} is not {prefix}<zid>/<version>/<slots>/<fingerprint>")),
    };
    let version =
        version.parse().map_err(|_| format!("{key:?}: the version {version:?} is not a number"))?;
    let slots = match slots.parse::<usize>() {
        Ok(n) if (1..=4096).contains(&n) => n,
        _ => {
            return Err(format!(
                "{key:?}: the slot count {slots:?} is not a number from 1 to 4096"
            ));
        }
    };
    let fingerprint = fingerprint
        .map(|f| Fingerprint::parse_chunk(f).map_err(|e| format!("{key:?}: {e}")))
        .transpose()?;
    Ok(WorkerToken { zid: zid.to_string(), version, slots, fingerprint })
}

/// A worker's job queryable.
pub fn worker_jobs(cluster: &str, zid: &str) -> String {
    format!("dirloco/{cluster}/evaluate/{zid}")
}

/// Where a run's generation summaries are published.
pub fn run_generation(cluster: &str, run: &str) -> String {
    format!("dirloco/{cluster}/runs/{run}/generation")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_round_trip_and_bad_ones_say_why() {
        let fingerprint = Fingerprint {
            worker: "0.1.0".into(),
            rapier: "0.36.1".into(),
            profile: 2,
            arch: "x86-64".into(),
            source: "ab".into(),
        };
        let key = worker_token("lab", "a1b2", 3, 4, &fingerprint);
        assert_eq!(
            parse_worker_token("lab", &key),
            Ok(WorkerToken {
                zid: "a1b2".into(),
                version: 3,
                slots: 4,
                fingerprint: Some(fingerprint)
            })
        );
        assert!(parse_worker_token("other", &key).unwrap_err().contains("not under"));
        assert!(
            parse_worker_token("lab", "dirloco/lab/workers/a1b2/1")
                .unwrap_err()
                .contains("<zid>/<version>/<slots>")
        );
        // An older worker's token still says its version, so that it can be refused by it.
        assert_eq!(parse_worker_token("lab", "dirloco/lab/workers/a1b2/2/4").unwrap().version, 2);
        assert!(
            parse_worker_token("lab", "dirloco/lab/workers/a1b2/3/4/junk")
                .unwrap_err()
                .contains("fingerprint")
        );
        assert!(
            parse_worker_token("lab", "dirloco/lab/workers/a1b2/x/4")
                .unwrap_err()
                .contains("version")
        );
        assert!(
            parse_worker_token("lab", "dirloco/lab/workers/a1b2/1/0")
                .unwrap_err()
                .contains("slot count")
        );
    }

    #[test]
    fn names_must_be_one_chunk() {
        assert!(check_chunk("cluster", "lab-2.b_c").is_ok());
        for bad in ["", "a/b", "a*", "a$b", "a?b", "a#b", "a b"] {
            assert!(check_chunk("cluster", bad).is_err(), "{bad:?}");
        }
    }
}
