//! The fitness a run optimises: `fitness = "…"` in the experiment config, absent for the
//! paper's Eq. 1-5.
//!
//! Every worker measures the same things of an evaluation (Eq. 1-5's components: δ,
//! distProjection, the penalty, the path's length, and Eq. 5 itself, `protocol::Fitness`); a
//! fitness is a function of those measures, applied by the run loop to each result before the
//! learner, the CSVs and the champions see it. So a new fitness needs no new worker, wire,
//! sim profile or build fingerprint, and a run's result cache (keyed by the request) holds
//! the measures, whatever the fitness.

use protocol::{EvaluationResult, Fitness};
use serde::{Deserialize, Serialize};

/// Which fitness a run optimises.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum FitnessName {
    /// Eq. 5 of the paper: distance along the target direction, weighed by how straight the
    /// path was and how close to the target its direction, less the penalty for ending off the
    /// target line.
    #[default]
    Directed,
    /// The distance travelled along the target direction only (Eq. 2's distProjection, in m):
    /// no weight for the path's straightness or its deviation.
    Projection,
}

impl FitnessName {
    /// Its word in configs.
    pub fn name(self) -> &'static str {
        match self {
            FitnessName::Directed => "directed",
            FitnessName::Projection => "projection",
        }
    }

    /// Whether it is the default (the key is then not written, so configs stay as they were).
    pub fn is_default(&self) -> bool {
        *self == FitnessName::default()
    }

    /// The fitness of one valid evaluation's measures.
    pub fn of(self, measured: &Fitness) -> f64 {
        match self {
            FitnessName::Directed => measured.fitness,
            FitnessName::Projection => measured.dist_projection,
        }
    }

    /// `result` with its fitness (`Fitness::fitness`, what `EvaluationResult::score` reads)
    /// set to this one's; the other measures stay as measured. The paper's fitness changes
    /// nothing, bit for bit.
    pub fn apply(self, mut result: EvaluationResult) -> EvaluationResult {
        if self != FitnessName::Directed
            && let Some(f) = result.fitness.as_mut()
        {
            f.fitness = self.of(f);
        }
        result
    }

    /// The two objectives a multi-objective learner (NSGA-II) minimises, for a result:
    /// (−distProjection, δ in degrees) for both fitnesses, the distance and the direction it
    /// was made in; (+∞, +∞) for an invalid evaluation.
    pub fn objectives(self, result: &EvaluationResult) -> [f64; 2] {
        match (self, result.fitness) {
            (FitnessName::Directed | FitnessName::Projection, Some(f)) => {
                [-f.dist_projection, f.delta.to_degrees()]
            }
            (_, None) => [f64::INFINITY, f64::INFINITY],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::Validity;

    fn result(fitness: Option<Fitness>) -> EvaluationResult {
        let validity =
            if fitness.is_some() { Validity::Valid } else { Validity::Invalid("test".into()) };
        EvaluationResult { trajectory: vec![], fitness, validity, sim_seconds: 1.0 }
    }

    #[test]
    fn the_paper_fitness_changes_nothing_and_projection_reads_distance() {
        let measured = Fitness {
            delta: 0.3,
            dist_projection: 1.25,
            penalty: 0.002,
            length_tra: 2.0,
            fitness: 0.42,
        };
        let r = result(Some(measured));
        assert_eq!(FitnessName::Directed.apply(r.clone()), r);
        let p = FitnessName::Projection.apply(r.clone());
        assert_eq!(p.score(), 1.25);
        assert_eq!(p.fitness.unwrap().delta, 0.3, "the other measures stay");
        let invalid = result(None);
        assert_eq!(FitnessName::Projection.apply(invalid.clone()).score(), f64::NEG_INFINITY);
        assert_eq!(FitnessName::Projection.objectives(&invalid), [f64::INFINITY; 2]);
        assert_eq!(FitnessName::Directed.objectives(&r), [-1.25, 0.3f64.to_degrees()]);
    }

    #[test]
    fn the_key_is_absent_at_its_default_and_a_bad_name_is_refused() {
        #[derive(Serialize, Deserialize, Debug, PartialEq)]
        struct C {
            #[serde(default, skip_serializing_if = "FitnessName::is_default")]
            fitness: FitnessName,
        }
        assert_eq!(toml::to_string(&C { fitness: FitnessName::Directed }).unwrap(), "");
        assert_eq!(
            toml::from_str::<C>("fitness = \"projection\"").unwrap().fitness,
            FitnessName::Projection
        );
        let err = toml::from_str::<C>("fitness = \"speed\"").unwrap_err().to_string();
        assert!(err.contains("speed") && err.contains("projection"), "{err}");
    }
}
