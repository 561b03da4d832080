//! A build's fingerprint: everything besides the request that decides an evaluation's
//! result. Workers announce it in their liveliness token, and a coordinator gives work only
//! to workers whose fingerprint equals its own, so that a run does not depend on which build
//! answered.
//!
//! It travels as one key chunk, `w<worker>_r<rapier>_p<profile>_a<arch>_s<source>`, so a
//! coordinator can say which part differs.

/// What decides a build's results. The protocol version is in the token's key already.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fingerprint {
    /// The worker crate's version.
    pub worker: String,
    /// rapier3d's version and features, e.g. `0.36.1+enhanced-determinism`, or `noop` for the
    /// simulator that does nothing (benchmarks of the dispatch path).
    pub rapier: String,
    /// [`crate::profile::PROFILE_VERSION`].
    pub profile: u32,
    /// The target architecture (`_` written as `-`).
    pub arch: String,
    /// A digest of the simulator's and the protocol's sources and of the dependency lock, in
    /// hex: two builds of the same tree agree, two of different trees do not.
    pub source: String,
}

impl Fingerprint {
    /// The key chunk.
    pub fn to_chunk(&self) -> String {
        format!(
            "w{}_r{}_p{}_a{}_s{}",
            self.worker, self.rapier, self.profile, self.arch, self.source
        )
    }

    /// Reads a key chunk; the error says what is wrong with it.
    pub fn parse_chunk(chunk: &str) -> Result<Fingerprint, String> {
        let fields: Vec<&str> = chunk.split('_').collect();
        let [w, r, p, a, s] = fields[..] else {
            return Err(format!(
                "the fingerprint {chunk:?} is not w<worker>_r<rapier>_p<profile>_a<arch>_s<source>"
            ));
        };
        let field = |text: &'static str, prefix: char, value: &str| -> Result<String, String> {
            value
                .strip_prefix(prefix)
                .filter(|v| !v.is_empty())
                .map(str::to_string)
                .ok_or_else(|| format!("the fingerprint {chunk:?} has no {text} ({prefix}...)"))
        };
        let profile = field("profile version", 'p', p)?;
        Ok(Fingerprint {
            worker: field("worker version", 'w', w)?,
            rapier: field("rapier version", 'r', r)?,
            profile: profile.parse().map_err(|_| {
                format!(
                    "the fingerprint {chunk:?}: the profile version {profile:?} is not a number"
                )
            })?,
            arch: field("architecture", 'a', a)?,
            source: field("source digest", 's', s)?,
        })
    }

    /// How `other` differs from this one, e.g. `rapier 0.36.0 (here 0.36.1)`; empty when equal.
    pub fn differences(&self, other: &Fingerprint) -> Vec<String> {
        let mut d = Vec::new();
        let mut compare = |what: &str, here: String, there: String| {
            if here != there {
                d.push(format!("{what} {there} (here {here})"));
            }
        };
        compare("worker version", self.worker.clone(), other.worker.clone());
        compare("rapier", self.rapier.clone(), other.rapier.clone());
        compare("profile version", self.profile.to_string(), other.profile.to_string());
        compare("architecture", self.arch.clone(), other.arch.clone());
        compare("source digest", self.source.clone(), other.source.clone());
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn here() -> Fingerprint {
        Fingerprint {
            worker: "0.1.0".into(),
            rapier: "0.36.1+enhanced-determinism".into(),
            profile: 2,
            arch: "x86-64".into(),
            source: "0123456789abcdef".into(),
        }
    }

    #[test]
    fn fnv1a_is_the_published_function() {
        use crate::fnv::{FNV_OFFSET, fnv1a};
        // The FNV reference's test vectors (www.isthe.com/chongo/tech/comp/fnv).
        assert_eq!(fnv1a(b"", FNV_OFFSET), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a", FNV_OFFSET), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar", FNV_OFFSET), 0x85944171f73967e8);
    }

    #[test]
    fn the_chunk_round_trips_and_is_one_key_chunk() {
        let chunk = here().to_chunk();
        assert_eq!(chunk, "w0.1.0_r0.36.1+enhanced-determinism_p2_ax86-64_s0123456789abcdef");
        assert!(!chunk.contains(['/', '*', '$', '?', '#']));
        assert_eq!(Fingerprint::parse_chunk(&chunk), Ok(here()));
    }

    #[test]
    fn bad_chunks_say_why_and_differences_are_named() {
        assert!(
            Fingerprint::parse_chunk("w0.1.0_r0.36.1").unwrap_err().contains("w<worker>_r<rapier>")
        );
        assert!(
            Fingerprint::parse_chunk("w0.1.0_r0.36.1_px_ax_sx")
                .unwrap_err()
                .contains("profile version \"x\"")
        );
        assert!(
            Fingerprint::parse_chunk("w0.1.0_q0.36.1_p2_ax_sx")
                .unwrap_err()
                .contains("rapier version")
        );
        let mut other = here();
        other.rapier = "0.36.0+enhanced-determinism".into();
        other.source = "ffff".into();
        assert_eq!(
            here().differences(&other),
            [
                "rapier 0.36.0+enhanced-determinism (here 0.36.1+enhanced-determinism)",
                "source digest ffff (here 0123456789abcdef)"
            ]
        );
        assert!(here().differences(&here()).is_empty());
    }
}
