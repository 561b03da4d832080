//! The run's CSV files: opened for appending after the rows a checkpoint covers, and the
//! `evaluations.csv` row of one evaluation.

use crate::run::{Batch, EvaluationFacts};
use anyhow::{Context, bail};
use protocol::Validity;
use std::path::Path;

pub(super) fn evaluation_row(g: &Batch, i: usize, facts: &EvaluationFacts) -> String {
    let (r, origin) = (&g.results[i], &g.candidates[i].origin);
    let parent = |p: Option<u32>| p.map_or(String::new(), |p| p.to_string());
    let descent =
        format!("{},{},{}", origin.making, parent(origin.parents[0]), parent(origin.parents[1]));
    let mutation = origin.mutation.as_deref().unwrap_or_default();
    let reason = match &r.validity {
        Validity::Valid => String::new(),
        Validity::Invalid(why) => format!("\"{}\"", why.replace('"', "'")),
    };
    let generation = g.number;
    match r.fitness {
        Some(f) => format!(
            "{generation},{i},{descent},{},{},{},{},{},{},{},true,{reason},{mutation}\n",
            f.fitness,
            f.delta.to_degrees(),
            f.dist_projection,
            f.penalty,
            f.length_tra,
            facts.displacement,
            facts.oscillating_hinges
        ),
        None => format!(
            "{generation},{i},{descent},,,,,,,{},false,{reason},{mutation}\n",
            facts.oscillating_hinges
        ),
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
