//! Survivor selection: (μ + λ) on fitness alone, or age-fitness Pareto selection (after
//! Schmidt & Lipson 2011, as Cheney et al. 2018 use it to protect new morphologies): a body's
//! age is the generations since it was born, and a body survives by being on an early front
//! of (fitness, youth), so a newborn is judged first against the other newborns and not
//! against bodies that have had generations to be measured and selected.

use serde::{Deserialize, Serialize};

/// How survivors are chosen from the population and the newborns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// (μ + λ): the fittest μ.
    #[default]
    Plus,
    /// Age-fitness Pareto: fronts of non-dominated bodies in (higher fitness, lower age),
    /// taken whole in order, the last one cut by fitness.
    AgeFitness,
}

/// A body competing for survival.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contender {
    pub id: u32,
    pub fitness: f64,
    pub age: u32,
}

/// The fitter first, the older (lower id) first among equals.
fn by_fitness(a: &Contender, b: &Contender) -> std::cmp::Ordering {
    b.fitness.total_cmp(&a.fitness).then(a.id.cmp(&b.id))
}

/// The ids of the `mu` survivors of `pool`, fittest first.
pub fn survivors(selection: Selection, mut pool: Vec<Contender>, mu: usize) -> Vec<u32> {
    pool.sort_by(by_fitness);
    let kept = match selection {
        Selection::Plus => pool.into_iter().take(mu).collect(),
        Selection::AgeFitness => {
            let mut kept: Vec<Contender> = Vec::with_capacity(mu);
            let mut left = pool;
            while kept.len() < mu && !left.is_empty() {
                let dominated = |c: &Contender| {
                    left.iter().any(|d| {
                        d.fitness >= c.fitness
                            && d.age <= c.age
                            && (d.fitness > c.fitness || d.age < c.age)
                    })
                };
                let (front, rest): (Vec<Contender>, Vec<Contender>) =
                    left.iter().copied().partition(|c| !dominated(c));
                kept.extend(front.into_iter().take(mu - kept.len()));
                left = rest;
            }
            kept.sort_by(by_fitness);
            kept
        }
    };
    kept.into_iter().map(|c| c.id).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(id: u32, fitness: f64, age: u32) -> Contender {
        Contender { id, fitness, age }
    }

    #[test]
    fn plus_keeps_the_fittest() {
        let pool = vec![c(0, 1.0, 3), c(1, 0.2, 0), c(2, 0.5, 1), c(3, 0.5, 0)];
        assert_eq!(survivors(Selection::Plus, pool, 3), vec![0, 2, 3]);
    }

    #[test]
    fn age_fitness_keeps_the_best_newborn_over_an_old_body_that_is_fitter() {
        // Fronts: {0 (fittest), 2 (age 1, fitter than any younger), 3 (the best newborn)},
        // then {4, 1}: 4 is dominated by 2, 1 by 3.
        let pool = vec![c(0, 1.0, 5), c(1, 0.2, 0), c(2, 0.6, 1), c(3, 0.4, 0), c(4, 0.5, 4)];
        assert_eq!(survivors(Selection::AgeFitness, pool.clone(), 3), vec![0, 2, 3]);
        assert_eq!(
            survivors(Selection::Plus, pool.clone(), 3),
            vec![0, 2, 4],
            "plus keeps the old 0.5 over the newborn 0.4"
        );
        // Of the second front, the fitter is taken first when it is cut.
        assert_eq!(survivors(Selection::AgeFitness, pool.clone(), 4), vec![0, 2, 4, 3]);
        assert_eq!(survivors(Selection::AgeFitness, pool, 9).len(), 5);
    }

    #[test]
    fn equal_bodies_do_not_dominate_each_other_and_the_younger_of_equal_fitness_does() {
        let pool = vec![c(0, 0.5, 2), c(1, 0.5, 2), c(2, 0.1, 3)];
        assert_eq!(survivors(Selection::AgeFitness, pool, 2), vec![0, 1]);
        let pool = vec![c(0, 0.5, 2), c(1, 0.5, 1), c(2, 0.1, 0)];
        assert_eq!(
            survivors(Selection::AgeFitness, pool, 2),
            vec![1, 2],
            "1 dominates 0; 2 is the youngest"
        );
    }
}
