//! This build's [`Fingerprint`], announced in the worker token and checked by coordinators.

use protocol::Fingerprint;

/// rapier3d's features as the workspace's Cargo.toml enables them (a test checks that it
/// does): `enhanced-determinism` is what makes results equal across machines.
pub const RAPIER_FEATURES: &str = "enhanced-determinism";

/// The fingerprint of this build's simulator.
pub fn of_build() -> Fingerprint {
    Fingerprint {
        worker: env!("CARGO_PKG_VERSION").to_string(),
        rapier: format!("{}+{RAPIER_FEATURES}", env!("DIRLOCO_RAPIER_VERSION")),
        profile: protocol::profile::PROFILE_VERSION,
        arch: std::env::consts::ARCH.replace('_', "-"),
        source: env!("DIRLOCO_SOURCE_DIGEST").to_string(),
    }
}

/// The fingerprint of this build's no-op simulator (`worker serve --noop`): its results are
/// not a simulation's, so no real coordinator may take them.
pub fn of_noop() -> Fingerprint {
    Fingerprint { rapier: "noop".to_string(), ..of_build() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fingerprint_names_the_rapier_the_workspace_builds() {
        let manifest =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../Cargo.toml"))
                .unwrap();
        let table: toml::Table = toml::from_str(&manifest).unwrap();
        let rapier = &table["workspace"]["dependencies"]["rapier3d"];
        let features: Vec<&str> =
            rapier["features"].as_array().unwrap().iter().map(|f| f.as_str().unwrap()).collect();
        assert_eq!(features.join("+"), RAPIER_FEATURES);
        let f = of_build();
        assert!(
            f.rapier.starts_with(rapier["version"].as_str().unwrap()),
            "{} against {}",
            f.rapier,
            rapier["version"]
        );
        assert_eq!(f.source.len(), 16);
        assert_eq!(Fingerprint::parse_chunk(&f.to_chunk()), Ok(f.clone()));
        assert_ne!(of_noop(), f);
    }
}
