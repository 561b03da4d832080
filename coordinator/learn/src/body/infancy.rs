//! A body's fitness from its infancies (issue 34). One infancy of 50 evaluations varies
//! several-fold between seeds on the same body, so a body may learn more than once (k
//! infancies at birth, or one more each generation it survives), and its fitness is an
//! aggregate of the infancies selection reads.

use serde::{Deserialize, Serialize};

/// What a body learned in its infancy (the mean over its targets), or the aggregate of
/// several infancies ([`summary`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Learned {
    /// The best Eq. 5 fitness learned; None if a target had no valid evaluation.
    pub fitness: Option<f64>,
    /// δ and distProjection of the best.
    pub delta_deg: f64,
    pub dist_projection: f64,
    /// The best at the end of infancy less the best of its first batch.
    pub gain: f64,
    pub evaluations: usize,
}

/// One infancy a body learned.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Infancy {
    /// 0 for the newborn's first (its folder and seed are those of a single-infancy
    /// evolution); later ones count on.
    pub index: u32,
    /// Learned from scratch beside inherited ones (Lamarckian `scratch_infancy`); a
    /// Darwinian body's infancies are all from scratch but are not marked.
    pub scratch: bool,
    /// The body generation it was learned in.
    pub generation: u32,
    pub learned: Learned,
}

/// How a body's infancies make its fitness.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    /// Their mean.
    #[default]
    Mean,
    /// Their `quantile` (linear between order statistics): a low one rewards a body that
    /// learns well every time over one that was lucky once.
    Quantile,
}

/// Which of a Lamarckian body's infancies selection reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reads {
    /// Those that start from the parent's gait (a body without a parent: its own).
    #[default]
    Inherited,
    /// Only those learned from scratch (`scratch_infancy`): the body apart from its lineage's
    /// gait.
    Scratch,
    /// Both.
    All,
}

/// A setting's value by its name in evolve.toml (`"mean"`, `"age_fitness"` …), for the
/// command line's flags: one spelling for both.
pub fn by_name<T: serde::de::DeserializeOwned>(name: &str) -> Result<T, String> {
    T::deserialize(serde::de::value::StrDeserializer::<serde::de::value::Error>::new(name))
        .map_err(|e| e.to_string())
}

impl Reads {
    pub fn reads(self, infancy: &Infancy) -> bool {
        match self {
            Reads::Inherited => !infancy.scratch,
            Reads::Scratch => infancy.scratch,
            Reads::All => true,
        }
    }
}

/// The `q` quantile of `values` (not empty), linear between order statistics (numpy's
/// default): 0 is the least, 1 the greatest.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let at = q * (v.len() - 1) as f64;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    v[lo] + (at - lo as f64) * (v[hi] - v[lo])
}

/// The summary selection reads of `infancies` (those `reads` takes): the aggregate fitness,
/// and the means of their δ, distProjection and gain; evaluations count every infancy.
/// No fitness if none is read or a read one has none (a target never valid). A single
/// infancy gives exactly its own values.
pub fn summary(
    infancies: &[Infancy],
    reads: Reads,
    aggregate: Aggregate,
    q: f64,
) -> Option<Learned> {
    if infancies.is_empty() {
        return None;
    }
    let evaluations = infancies.iter().map(|i| i.learned.evaluations).sum();
    let read: Vec<&Learned> =
        infancies.iter().filter(|i| reads.reads(i)).map(|i| &i.learned).collect();
    let fitness: Option<Vec<f64>> = read.iter().map(|l| l.fitness).collect();
    let none = Learned {
        fitness: None,
        delta_deg: f64::NAN,
        dist_projection: f64::NAN,
        gain: f64::NAN,
        evaluations,
    };
    let Some(fitness) = fitness.filter(|f| !f.is_empty()) else { return Some(none) };
    if let [one] = read.as_slice() {
        return Some(Learned { evaluations, ..**one });
    }
    let n = read.len() as f64;
    let mean = |f: fn(&Learned) -> f64| read.iter().map(|l| f(l)).sum::<f64>() / n;
    let aggregate = match aggregate {
        Aggregate::Mean => fitness.iter().sum::<f64>() / n,
        Aggregate::Quantile => quantile(&fitness, q),
    };
    Some(Learned {
        fitness: Some(aggregate),
        delta_deg: mean(|l| l.delta_deg),
        dist_projection: mean(|l| l.dist_projection),
        gain: mean(|l| l.gain),
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn infancy(index: u32, scratch: bool, fitness: Option<f64>) -> Infancy {
        Infancy {
            index,
            scratch,
            generation: 0,
            learned: Learned {
                fitness,
                delta_deg: index as f64,
                dist_projection: 1.0,
                gain: 0.5,
                evaluations: 50,
            },
        }
    }

    #[test]
    fn quantiles_are_linear_between_order_statistics() {
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.0), 1.0);
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.5), 2.0);
        assert_eq!(quantile(&[4.0, 0.0], 0.25), 1.0);
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.25), 2.0);
        assert_eq!(quantile(&[7.0], 0.25), 7.0);
    }

    #[test]
    fn one_infancy_is_itself_and_several_are_aggregated() {
        let one = [infancy(0, false, Some(0.3))];
        assert_eq!(
            summary(&one, Reads::Inherited, Aggregate::Quantile, 0.25),
            Some(one[0].learned)
        );
        let three = [
            infancy(0, false, Some(0.9)),
            infancy(1, false, Some(0.1)),
            infancy(2, true, Some(0.2)),
        ];
        let mean = summary(&three, Reads::Inherited, Aggregate::Mean, 0.25).unwrap();
        assert_eq!((mean.fitness, mean.delta_deg, mean.evaluations), (Some(0.5), 0.5, 150));
        let low = summary(&three, Reads::Inherited, Aggregate::Quantile, 0.25).unwrap();
        assert!((low.fitness.unwrap() - 0.3).abs() < 1e-12, "{low:?}");
        assert_eq!(
            summary(&three, Reads::Scratch, Aggregate::Mean, 0.25).unwrap().fitness,
            Some(0.2)
        );
        assert!(
            (summary(&three, Reads::All, Aggregate::Mean, 0.25).unwrap().fitness.unwrap() - 0.4)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn a_read_infancy_without_fitness_leaves_the_body_without_and_none_read_is_none() {
        let two = [infancy(0, false, Some(0.9)), infancy(1, false, None)];
        let s = summary(&two, Reads::Inherited, Aggregate::Mean, 0.25).unwrap();
        assert_eq!((s.fitness, s.evaluations), (None, 100));
        assert_eq!(
            summary(&two, Reads::Scratch, Aggregate::Mean, 0.25).unwrap().fitness,
            None,
            "no scratch infancy is read"
        );
        assert_eq!(summary(&[], Reads::Inherited, Aggregate::Mean, 0.25), None);
    }
}
