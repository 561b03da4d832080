//! How bodies evolve: μ, λ, the generations and budgets, survivor selection, what selection
//! reads, re-measurement, and the cheap rungs a newborn is screened on (issue 43).

use super::infancy::{Aggregate, Reads};
use super::operators::BodyOperators;
use super::selection::Selection;
use serde::{Deserialize, Serialize};

/// How bodies evolve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvolutionSettings {
    /// μ: the population that survives each generation (and the number of random bodies of
    /// generation 0).
    pub bodies: usize,
    /// λ: the newborns of each generation after the first.
    pub offspring: usize,
    /// Generations, generation 0 (the random bodies) included.
    pub body_generations: u32,
    /// Parents are the fittest of this many bodies of the population, drawn with replacement.
    pub tournament: usize,
    /// The chance that a newborn is the crossover of two parents rather than a mutant of one.
    pub crossover_rate: f64,
    pub operators: BodyOperators,
    // Issue 34. Each default is what an evolution before it did, so an evolve.toml without
    // the key resumes as it began.
    /// Infancies each newborn learns at birth, with independent seeds.
    pub infancies: usize,
    /// How a body's infancies make the fitness selection reads: `mean` or `quantile`.
    pub aggregate: Aggregate,
    /// The quantile `aggregate = "quantile"` takes (0.25: the lower quartile).
    pub quantile: f64,
    /// Re-measurement: each generation a survivor learns once more with a fresh seed, until
    /// selection reads this many of its infancies (0: never).
    pub remeasure_cap: usize,
    /// Re-measure only the fittest this many survivors a generation (0: all under the cap).
    pub remeasure_best: usize,
    /// Lamarckian: each newborn also learns once from scratch, beside its inherited infancies.
    pub scratch_infancy: bool,
    /// Which infancies a Lamarckian body's fitness is read from: `inherited`, `scratch`, `all`.
    pub selection_reads: Reads,
    /// Survivor selection: `plus` ((μ + λ)) or `age_fitness` (Pareto over fitness and age).
    pub selection: Selection,
    /// A newborn whose layout equals a living body's (a survivor's or an earlier newborn's of
    /// its generation) is bred again, up to the operators' `attempts`.
    pub distinct: bool,
    /// The evolution spends at most this many evaluations: it ends after the last
    /// generation that fits (0: no bound but `body_generations`).
    pub max_evaluations: usize,
    // Issue 43. Absent from evolve.toml, each means off, and is not written when off, so an
    // evolution without them writes the files it wrote before.
    /// The cheap rungs of a screened infancy, learned before the full one: every newborn
    /// learns the first, the fittest `promote` of each rung's bodies the next (empty: off).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rungs: Vec<Rung>,
    /// The share of a rung's bodies that goes on to the next rung (`"1/3"`); with rungs only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub promote: Option<Promote>,
    /// The evolution simulates at most this many seconds (settling and duration of every
    /// evaluation simulated; a cache hit costs nothing): it ends after the last generation
    /// that fits (0: no such bound).
    #[serde(skip_serializing_if = "is_zero")]
    pub max_simulated_seconds: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// One cheap rung of a screened infancy (issue 43): each body of its cohort learns
/// `evaluations` evaluations of `duration_seconds` (after settling) each, from scratch.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rung {
    pub evaluations: usize,
    pub duration_seconds: f64,
}

impl Rung {
    /// `10x20`: 10 evaluations of 20 s.
    pub fn parse(text: &str) -> Result<Rung, String> {
        let bad = || {
            format!(
                "rung `{text}`: expected EVALUATIONSxSECONDS, e.g. 10x20 (10 evaluations of 20 s)"
            )
        };
        let (n, d) = text.split_once(['x', 'X']).ok_or_else(bad)?;
        let rung = Rung {
            evaluations: n.trim().parse().map_err(|_| bad())?,
            duration_seconds: d.trim().parse().map_err(|_| bad())?,
        };
        Ok(rung)
    }
}

impl std::fmt::Display for Rung {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.evaluations, self.duration_seconds)
    }
}

/// The share of a rung's bodies promoted to the next, as an exact fraction, so that the
/// cohort sizes are integers on every machine (1/3 as a float would give 31 bodies for 10).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Promote {
    pub numerator: u32,
    pub denominator: u32,
}

impl Promote {
    /// `1/3`, or `1`; refused outside (0, 1].
    pub fn parse(text: &str) -> Result<Promote, String> {
        let bad = |why: &str| format!("promote `{text}`: {why}");
        let (n, d) = text.split_once('/').unwrap_or((text, "1"));
        let (numerator, denominator): (u32, u32) = match (n.trim().parse(), d.trim().parse()) {
            (Ok(n), Ok(d)) => (n, d),
            _ => return Err(bad("expected a fraction such as 1/3")),
        };
        if numerator == 0 || denominator == 0 || numerator > denominator {
            return Err(bad("the fraction promoted must be in (0, 1]"));
        }
        Ok(Promote { numerator, denominator })
    }

    /// The bodies a rung needs so that `promoted` of them go on: ⌈promoted / fraction⌉.
    pub fn cohort(self, promoted: usize) -> usize {
        (promoted * self.denominator as usize).div_ceil(self.numerator as usize)
    }
}

impl TryFrom<String> for Promote {
    type Error = String;
    fn try_from(text: String) -> Result<Promote, String> {
        Promote::parse(&text)
    }
}

impl From<Promote> for String {
    fn from(p: Promote) -> String {
        format!("{}/{}", p.numerator, p.denominator)
    }
}

impl Default for EvolutionSettings {
    fn default() -> Self {
        EvolutionSettings {
            bodies: 20,
            offspring: 10,
            body_generations: 15,
            tournament: 4,
            crossover_rate: 0.5,
            operators: BodyOperators::default(),
            infancies: 1,
            aggregate: Aggregate::Mean,
            quantile: 0.25,
            remeasure_cap: 0,
            remeasure_best: 0,
            scratch_infancy: false,
            selection_reads: Reads::Inherited,
            selection: Selection::Plus,
            distinct: false,
            max_evaluations: 0,
            rungs: Vec::new(),
            promote: None,
            max_simulated_seconds: 0.0,
        }
    }
}

impl EvolutionSettings {
    pub fn validate(&self) -> Result<(), String> {
        if self.bodies < 1 || self.offspring < 1 || self.body_generations < 1 || self.tournament < 1
        {
            return Err(format!(
                "bodies ({}), offspring ({}), body_generations ({}) and tournament ({}) must each be at least 1",
                self.bodies, self.offspring, self.body_generations, self.tournament
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover_rate) {
            return Err(format!("crossover_rate {} must be in [0, 1]", self.crossover_rate));
        }
        if self.infancies < 1 {
            return Err("infancies must be at least 1".into());
        }
        if !(0.0..=1.0).contains(&self.quantile) {
            return Err(format!("quantile {} must be in [0, 1]", self.quantile));
        }
        if self.remeasure_cap == 0 && self.remeasure_best > 0 {
            return Err(format!(
                "remeasure_best {} needs remeasure_cap, the most infancies a body is measured by",
                self.remeasure_best
            ));
        }
        if self.selection_reads == Reads::Scratch && !self.scratch_infancy {
            return Err("selection_reads = \"scratch\" needs scratch_infancy = true: there is no infancy from scratch to read".into());
        }
        for (k, rung) in self.rungs.iter().enumerate() {
            if rung.evaluations == 0 {
                return Err(format!("rung {} ({rung}): a rung needs at least 1 evaluation", k + 1));
            }
            if !(rung.duration_seconds.is_finite() && rung.duration_seconds > 0.0) {
                return Err(format!(
                    "rung {} ({rung}): its duration must be a positive number of seconds",
                    k + 1
                ));
            }
        }
        match (self.rungs.is_empty(), self.promote) {
            (false, None) => return Err(
                "rungs need promote, the share of each rung's bodies that goes on (e.g. \"1/3\")"
                    .into(),
            ),
            (true, Some(p)) => {
                return Err(format!(
                    "promote {} needs rungs: without them every newborn learns the full infancy",
                    String::from(p)
                ));
            }
            _ => {}
        }
        if !(self.max_simulated_seconds.is_finite() && self.max_simulated_seconds >= 0.0) {
            return Err(format!(
                "max_simulated_seconds {} must be a number of seconds, 0 for no bound",
                self.max_simulated_seconds
            ));
        }
        self.operators.validate().map_err(|e| format!("operators: {e}"))
    }

    /// Whether newborns learn in rungs (issue 43).
    pub fn screened(&self) -> bool {
        !self.rungs.is_empty()
    }

    /// The bodies that learn each rung, the full infancy last, so that `finishing` finish it:
    /// `[finishing]` without rungs.
    pub fn cohorts(&self, finishing: usize) -> Vec<usize> {
        let mut sizes = vec![finishing];
        if let Some(promote) = self.promote {
            for _ in &self.rungs {
                sizes.push(promote.cohort(*sizes.last().expect("not empty")));
            }
        }
        sizes.reverse();
        sizes
    }

    /// The newborns of a generation: enough for `bodies` (generation 0) or `offspring` to
    /// finish the full infancy.
    pub fn newborns(&self, generation: u32) -> usize {
        self.cohorts(if generation == 0 { self.bodies } else { self.offspring })[0]
    }
}
