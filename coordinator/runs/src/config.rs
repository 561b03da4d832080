//! How a run gets its evaluations; the learner parameters ([`ExperimentConfig`] and its
//! sections) are the learning crate's (`learn::config`), re-exported here under the names the
//! run, suite and evolution configs use.

use serde::{Deserialize, Serialize};

pub use learn::config::*;

/// How a run gets its evaluations; no effect on what it learns, whichever the learner, so it
/// is the run's setting (`RunConfig::evaluation`, a suite's `[evaluation]`), not one of
/// [`ExperimentConfig`]'s learner parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationConfig {
    /// A candidate whose request (body, controller bits, target, profile) equals one the run
    /// has already evaluated (an elite, an unmutated clone) gets that evaluation's result
    /// without a simulation. Simulations are deterministic, so the run is the same with it off;
    /// only the count of simulations differs.
    pub cache: bool,
}

impl Default for EvaluationConfig {
    fn default() -> Self {
        EvaluationConfig { cache: true }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_default_file_equals_the_built_in_defaults() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../experiments/default.toml"
        ))
        .unwrap();
        let file: ExperimentConfig = toml::from_str(&text).unwrap();
        assert_eq!(file, ExperimentConfig::default());
        file.validate().unwrap();
    }

    #[test]
    fn the_paper_learner_and_the_ablation_variants_state_every_key() {
        // They must not follow the defaults when those change: every key of every learner
        // section is in the file.
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../experiments");
        let defaults = toml::Value::try_from(ExperimentConfig::default()).unwrap();
        let mut files = vec![format!("{dir}/paper-learner.toml")];
        for entry in std::fs::read_dir(format!("{dir}/ablation")).unwrap() {
            let path = entry.unwrap().path().display().to_string();
            if path.ends_with(".toml") && !path.ends_with("-profile.toml") {
                files.push(path);
            }
        }
        assert!(files.len() > 5, "{files:?}");
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            let parsed: ExperimentConfig =
                toml::from_str(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
            parsed.validate().unwrap();
            let value: toml::Value = toml::from_str(&text).unwrap();
            for section in ["evolution", "mutation", "species", "cppn", "substrate"] {
                let keys = |v: &toml::Value| {
                    v[section].as_table().unwrap().keys().cloned().collect::<Vec<_>>()
                };
                assert_eq!(keys(&value), keys(&defaults), "{file} [{section}]");
            }
        }
        let paper: ExperimentConfig =
            toml::from_str(&std::fs::read_to_string(format!("{dir}/paper-learner.toml")).unwrap())
                .unwrap();
        assert_eq!(
            (paper.mutation.weight_sigma, paper.substrate.oscillator_weights),
            (0.8, OscillatorWeights::Independent)
        );
    }

    #[test]
    fn partial_files_keep_defaults_and_unknown_keys_are_refused() {
        let c: ExperimentConfig = toml::from_str("[evolution]\ngenerations = 7\n").unwrap();
        assert_eq!(c.evolution.generations, 7);
        assert_eq!(c.evolution.population, 20);
        assert!(toml::from_str::<ExperimentConfig>("[evolution]\ngenerashuns = 7\n").is_err());
        let mut bad = ExperimentConfig::default();
        bad.evolution.mutation_probability = 1.5;
        assert!(bad.validate().unwrap_err().contains("mutation_probability"));
    }
}
