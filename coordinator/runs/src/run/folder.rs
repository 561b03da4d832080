//! The run's CSV files: opened for appending after the rows a checkpoint covers, and the
//! `evaluations.csv` row of one evaluation.

use crate::rows::EvaluationRow;
use crate::run::{Batch, EvaluationFacts};
use anyhow::{Context, bail};
use protocol::Validity;
use std::path::Path;

/// Evaluation `i` of batch `g` as its row of `evaluations.csv`.
pub(super) fn evaluation_row(g: &Batch, i: usize, facts: &EvaluationFacts) -> EvaluationRow {
    let (r, origin) = (&g.results[i], &g.candidates[i].origin);
    let reason = match &r.validity {
        Validity::Valid => None,
        Validity::Invalid(why) => Some(why.clone()),
    };
    let f = r.fitness;
    EvaluationRow {
        generation: g.number,
        individual: i,
        origin: origin.making.to_string(),
        parent1: origin.parents[0],
        parent2: origin.parents[1],
        fitness: f.map(|f| f.fitness),
        delta_deg: f.map(|f| f.delta.to_degrees()),
        dist_projection_m: f.map(|f| f.dist_projection),
        penalty: f.map(|f| f.penalty),
        length_tra_m: f.map(|f| f.length_tra),
        displacement_m: f.map(|_| facts.displacement),
        oscillating_hinges: facts.oscillating_hinges,
        valid: f.is_some(),
        reason,
        mutation: origin.mutation.clone().unwrap_or_default(),
    }
}

pub(crate) fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    protocol::files::write_atomic(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Opens a CSV for appending after its header and its first `keep` rows (a fresh file when
/// `keep` is 0); a file with fewer rows than that is damaged. Rows under an older header,
/// one that `header` extends by columns at the end, get those columns empty.
pub(crate) fn open(
    path: &Path,
    header: &str,
    keep: usize,
) -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
    let mut text = format!("{header}\n");
    if keep > 0 {
        let old = std::fs::read_to_string(path)
            .with_context(|| format!("reading {} to resume", path.display()))?;
        let old_header = old.lines().next().unwrap_or_default();
        let padding = match header.strip_prefix(old_header) {
            Some("") => String::new(),
            Some(added) if added.starts_with(',') => ",".repeat(added.matches(',').count()),
            _ => bail!(
                "{} has the columns `{old_header}`, which this coordinator does not continue: the run folder is damaged or from another version",
                path.display()
            ),
        };
        let rows: Vec<&str> = old.lines().skip(1).take(keep).collect();
        if rows.len() < keep {
            bail!(
                "{} has {} rows, the checkpoint expects {keep}: the run folder is damaged",
                path.display(),
                rows.len()
            );
        }
        text.extend(rows.iter().flat_map(|r| [*r, padding.as_str(), "\n"]));
    }
    write(path, &text)?;
    let f = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    Ok(std::io::BufWriter::new(f))
}
