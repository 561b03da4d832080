//! Where each result of a batch comes from: only requests the run has not seen are simulated,
//! the first of equal ones once; the rest are served from the batch itself or from the run's
//! [`ResultCache`].

use super::cache::{self, Known, ResultCache};
use super::{Champion, EvaluationFacts};
use crate::evaluator::{Evaluator, Indexed};
use learn::Candidate;
use protocol::{CpgParams, EvaluationRequest, EvaluationResult};
use std::collections::HashMap;
use std::collections::hash_map::Entry;

/// Where one result of a batch comes from.
enum Source {
    /// The simulation at this place of the thinned batch sent to the evaluator.
    Simulated(usize),
    /// An earlier individual of the same batch with an equal request.
    SameAs(usize),
    /// An evaluation of an earlier batch.
    Cached(Known),
}

/// Whether two controllers are the same bit for bit (`==` would take 0.0 for −0.0).
fn same_controller(a: &CpgParams, b: &CpgParams) -> bool {
    postcard::to_stdvec(a).ok() == postcard::to_stdvec(b).ok()
}

/// The results of batch `number` and their facts, in its order, and how many were simulated.
/// Without a `cache`, every request is simulated. `champions` are the run's so far: a cached
/// result that would join them takes their trajectory.
pub(super) fn evaluate(
    number: u32,
    candidates: &[Candidate],
    requests: &[EvaluationRequest],
    mut cache: Option<&mut ResultCache>,
    champions: &[Champion],
    evaluator: &mut dyn Evaluator,
    facts_of: impl Fn(&EvaluationResult, &CpgParams) -> EvaluationFacts,
) -> anyhow::Result<(Vec<EvaluationResult>, Vec<EvaluationFacts>, usize)> {
    let keys: Vec<cache::Key> =
        if cache.is_some() { requests.iter().map(ResultCache::key).collect() } else { Vec::new() };
    let mut sources = Vec::with_capacity(requests.len());
    let mut to_simulate: Vec<Indexed> = Vec::new();
    let mut served = Vec::new();
    // The first individual of the batch with each key (a population may be large).
    let mut first_with: HashMap<cache::Key, usize> = HashMap::new();
    for (i, request) in requests.iter().enumerate() {
        let source = match &cache {
            None => None,
            Some(cache) => match (cache.get(&keys[i]), first_with.entry(keys[i])) {
                (Some(known), _) => Some(Source::Cached(known.clone())),
                (None, Entry::Occupied(first)) => Some(Source::SameAs(*first.get())),
                (None, Entry::Vacant(slot)) => {
                    slot.insert(i);
                    None
                }
            },
        };
        let source = source.unwrap_or_else(|| {
            to_simulate.push(Indexed { individual: i as u32, request });
            Source::Simulated(to_simulate.len() - 1)
        });
        if !matches!(source, Source::Simulated(_)) {
            served.push(i as u32);
        }
        sources.push(source);
    }
    let simulated = if to_simulate.is_empty() {
        Vec::new()
    } else {
        evaluator.evaluate(number, &to_simulate)?
    };
    anyhow::ensure!(
        simulated.len() == to_simulate.len(),
        "the evaluator returned {} results for {} requests",
        simulated.len(),
        to_simulate.len()
    );
    if !served.is_empty() {
        evaluator.served_from_cache(number, &served)?;
    }
    let mut results: Vec<EvaluationResult> = Vec::with_capacity(requests.len());
    let mut facts: Vec<EvaluationFacts> = Vec::with_capacity(requests.len());
    for (i, source) in sources.into_iter().enumerate() {
        let (result, fact) = match source {
            Source::Simulated(p) => {
                let fact = facts_of(&simulated[p], &candidates[i].controller);
                if let Some(cache) = cache.as_deref_mut() {
                    cache.insert(keys[i], &simulated[p], fact);
                }
                (simulated[p].clone(), fact)
            }
            Source::SameAs(j) => (results[j].clone(), facts[j]),
            // A cached result has no trajectory. It can become a champion only beside an
            // earlier champion of the same controller (it ties it, and earlier ones win
            // ties), whose result it then takes, trajectory and all.
            Source::Cached(known) => {
                let champion = champions
                    .iter()
                    .find(|c| same_controller(&c.controller, &candidates[i].controller));
                (champion.map_or_else(|| known.result(), |c| c.result.clone()), known.facts)
            }
        };
        results.push(result);
        facts.push(fact);
    }
    Ok((results, facts, simulated.len()))
}
