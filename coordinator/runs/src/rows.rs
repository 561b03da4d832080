//! One type per row of the CSV files a run folder and an evolution folder hold, written and
//! read by that type through the csv crate, in every crate that touches the file
//! (`dispatch.csv`, `evaluations.csv`, a run's and an evolution's `generations.csv`,
//! `bodies.csv`, `relearn.csv`). Columns a later issue appended and that only some folders
//! have are read as absent where missing and written after the row ([`line_with`]).
//!
//! The files stay byte for byte what earlier builds wrote, so that old folders read and
//! resume and a new run's files compare with a committed run's. serde's own formats differ
//! (a float as `1.0` or `-4.6e-8`, a free-text field without its quotes), so the fields are
//! formatted here ([`format`]) and the writer ([`writer`]) only joins them.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// A CSV writer of rows whose fields are formatted by their types: no header (a file's
/// header is written once, when it is made), no quoting of its own.
pub fn writer<W: Write>(out: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .quote_style(csv::QuoteStyle::Never)
        .from_writer(out)
}

/// The rows of a CSV's `text` (its header first) as `T`, by the header's column names; a
/// column `T` has a default for may be missing (a file of an older build). `path` names the
/// file in errors, with the line ([`record`]).
pub fn read<T: DeserializeOwned>(text: &[u8], path: &Path) -> anyhow::Result<Vec<T>> {
    let mut reader = csv::ReaderBuilder::new().from_reader(text);
    let header = reader
        .headers()
        .map_err(|e| anyhow::anyhow!("{}: no header row: {e}", path.display()))?
        .clone();
    reader
        .records()
        .map(|r| record(&r.map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?, &header, path))
        .collect()
}

/// One record of a CSV as `T`, by `header`'s column names. An error names the file and the
/// line, and the column and its text where one field is at fault.
pub fn record<T: DeserializeOwned>(
    record: &csv::StringRecord,
    header: &csv::StringRecord,
    path: &Path,
) -> anyhow::Result<T> {
    record.deserialize(Some(header)).map_err(|e| {
        let line = record.position().map_or(0, |p| p.line());
        let csv::ErrorKind::Deserialize { err, .. } = e.kind() else {
            return anyhow::anyhow!("{}, line {line}: {e}", path.display());
        };
        let field = err.field().map(|f| f as usize);
        match field.and_then(|f| Some((header.get(f)?, record.get(f)?))) {
            Some((name, text)) => anyhow::anyhow!(
                "{}, line {line}, column {name}: {text:?}: {}",
                path.display(),
                err.kind()
            ),
            None => anyhow::anyhow!("{}, line {line}: {}", path.display(), err.kind()),
        }
    })
}

/// One row as its line of CSV (newline included), for files that are appended to a line at a
/// time.
pub fn line<T: Serialize>(row: &T) -> anyhow::Result<String> {
    let mut w = writer(Vec::new());
    w.serialize(row)?;
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{}", e.error()))?;
    Ok(String::from_utf8(bytes)?)
}

/// How fields are written, as earlier builds wrote them.
pub mod format {
    use serde::Serializer;

    /// A number as Rust's `Display` writes it (the shortest text that reads back to the same
    /// bits, never an exponent); empty when there is none.
    pub fn number<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match x {
            Some(v) => s.collect_str(v),
            None => s.serialize_str(""),
        }
    }

    /// A number as `Display` writes it.
    pub fn display<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(x)
    }

    /// Seconds to three decimals (a generation's wall clock).
    pub fn millis<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{x:.3}"))
    }

    /// Free text quoted as [`quoted`] does; empty when there is none.
    pub fn quoted_or_empty<S: Serializer>(text: &Option<String>, s: S) -> Result<S::Ok, S::Error> {
        match text {
            Some(t) => quoted(t, s),
            None => s.serialize_str(""),
        }
    }

    /// Free text, always quoted, its own `"` made `'` (so that no escape is needed).
    pub fn quoted<S: Serializer>(text: &str, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("\"{}\"", text.replace('"', "'")))
    }

    /// Seconds to four decimals; empty when not measured.
    pub fn seconds<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match x {
            Some(v) => s.collect_str(&format_args!("{v:.4}")),
            None => s.serialize_str(""),
        }
    }
}

/// A row of `dispatch.csv`: one attempt at one evaluation of a run's batch (or one served
/// from the run's own results), by the cluster that sent it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DispatchRow {
    pub generation: u32,
    pub individual: u32,
    /// 0 for a cached result; 1 for the first time a job was sent, 2 for the second...
    pub attempt: u32,
    /// The worker's name as it gave it; empty for a cached result.
    pub worker: String,
    /// `accepted`, `verified`, `cached`, `requeued: why`, `wrong: ...`, `redone here: ...`.
    #[serde(serialize_with = "format::quoted")]
    pub outcome: String,
    /// The worker's wall and CPU seconds for the evaluation; empty when none was made.
    #[serde(serialize_with = "format::seconds")]
    pub wall_seconds: Option<f64>,
    #[serde(serialize_with = "format::seconds")]
    pub cpu_seconds: Option<f64>,
}

impl DispatchRow {
    pub const HEADER: &'static str =
        "generation,individual,attempt,worker,outcome,wall_seconds,cpu_seconds";
}

/// A row of a run's `evaluations.csv`: one evaluation of a batch, its descent, its fitness
/// and its measures. An invalid evaluation has no fitness, measures nor displacement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationRow {
    pub generation: u32,
    pub individual: usize,
    /// How the candidate was made (`initial`, `elite`, `mutant`, ...).
    pub origin: String,
    pub parent1: Option<u32>,
    pub parent2: Option<u32>,
    /// Eq. 5.
    #[serde(serialize_with = "format::number")]
    pub fitness: Option<f64>,
    #[serde(serialize_with = "format::number")]
    pub delta_deg: Option<f64>,
    #[serde(serialize_with = "format::number")]
    pub dist_projection_m: Option<f64>,
    #[serde(serialize_with = "format::number")]
    pub penalty: Option<f64>,
    #[serde(serialize_with = "format::number")]
    pub length_tra_m: Option<f64>,
    /// |T1 − T0| of the core on the ground.
    #[serde(serialize_with = "format::number")]
    pub displacement_m: Option<f64>,
    pub oscillating_hinges: usize,
    pub valid: bool,
    /// Why an invalid evaluation is invalid.
    #[serde(serialize_with = "format::quoted_or_empty")]
    pub reason: Option<String>,
    /// What the mutation changed; absent from runs made before it was recorded.
    #[serde(default)]
    pub mutation: String,
}

impl EvaluationRow {
    /// Columns are only ever added at the end, so that a run resumed from an older version
    /// keeps its rows (padded with empty fields).
    pub const HEADER: &'static str = "generation,individual,origin,parent1,parent2,fitness,delta_deg,dist_projection_m,penalty,length_tra_m,displacement_m,oscillating_hinges,valid,reason,mutation";
}

/// A row of a run's `generations.csv`: one batch's summary. Runs of older builds lack the
/// last columns (`simulations`, `learner_seconds`; a resumed one has them empty), and the
/// first runs the movers' columns (read as NaN, not measured) and the `_m` of two names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationRow {
    pub generation: u32,
    #[serde(serialize_with = "format::display")]
    pub best_fitness: f64,
    #[serde(serialize_with = "format::display")]
    pub mean_fitness: f64,
    #[serde(serialize_with = "format::display")]
    pub median_fitness: f64,
    #[serde(serialize_with = "format::display")]
    pub best_delta_deg: f64,
    #[serde(serialize_with = "format::display")]
    pub mean_delta_deg: f64,
    #[serde(serialize_with = "format::display", alias = "best_dist_projection")]
    pub best_dist_projection_m: f64,
    #[serde(serialize_with = "format::display", alias = "best_length_tra")]
    pub best_length_tra_m: f64,
    #[serde(serialize_with = "format::display", default = "not_measured")]
    pub mover_share: f64,
    #[serde(serialize_with = "format::display", default = "not_measured")]
    pub mean_delta_deg_movers: f64,
    #[serde(serialize_with = "format::display", default = "not_measured")]
    pub mean_child_minus_parent: f64,
    #[serde(serialize_with = "format::display", default = "not_measured")]
    pub mean_oscillating_hinges: f64,
    pub species: usize,
    pub evaluations: usize,
    #[serde(serialize_with = "format::millis")]
    pub wall_seconds: f64,
    #[serde(default)]
    pub simulations: Option<usize>,
    #[serde(serialize_with = "format::seconds", default)]
    pub learner_seconds: Option<f64>,
}

/// What a column absent from an older file holds: not measured.
fn not_measured() -> f64 {
    f64::NAN
}

impl GenerationRow {
    /// Columns are only ever added at the end (see [`EvaluationRow::HEADER`]).
    pub const HEADER: &'static str = "generation,best_fitness,mean_fitness,median_fitness,best_delta_deg,mean_delta_deg,best_dist_projection_m,best_length_tra_m,mover_share,mean_delta_deg_movers,mean_child_minus_parent,mean_oscillating_hinges,species,evaluations,wall_seconds,simulations,learner_seconds";
}

/// A row of a relearning's `relearn.csv`: one body's run of one seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RelearnRow {
    pub group: String,
    pub body: String,
    pub seed: u64,
    /// The run's best fitness.
    #[serde(serialize_with = "format::display")]
    pub best_fitness: f64,
    /// The body's fitness in the evolution it came from; empty for a hand-made or random one.
    #[serde(serialize_with = "format::number")]
    pub evolved_fitness: Option<f64>,
}

impl RelearnRow {
    pub const HEADER: &'static str = "group,body,seed,best_fitness,evolved_fitness";
}

/// One row as its line of CSV, with `tail`'s fields after its own (the columns a later
/// issue appended, written only where they apply).
pub fn line_with<T: Serialize, U: Serialize>(row: &T, tail: Option<&U>) -> anyhow::Result<String> {
    let line = line(row)?;
    match tail {
        None => Ok(line),
        Some(tail) => Ok(format!("{},{}", line.trim_end(), self::line(tail)?)),
    }
}

/// A number that is NaN when there is none, as `number` writes it: empty.
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// A row of an evolution's `bodies.csv`: one body in one generation, every body of the
/// population before selection and every newborn. Evolutions before issue 34 lack the
/// columns from `age` on; issue 43's (`rung`...) are written only with rungs ([`BodyRungs`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyRow {
    pub generation: u32,
    pub id: u32,
    /// The generation it was born in.
    pub born: u32,
    pub parent1: Option<u32>,
    pub parent2: Option<u32>,
    /// How it was made (`random`, `mutation`, `crossover`).
    pub operator: String,
    pub modules: usize,
    pub hinges: usize,
    pub limbs: usize,
    pub extremities: usize,
    #[serde(serialize_with = "format::display")]
    pub symmetry: f64,
    #[serde(serialize_with = "format::display")]
    pub coverage: f64,
    #[serde(serialize_with = "format::display")]
    pub proportion: f64,
    /// What selection reads; empty for a body that has not learned (a cheap rung's).
    #[serde(serialize_with = "format::number")]
    pub fitness: Option<f64>,
    #[serde(serialize_with = "format::number")]
    pub delta_deg: Option<f64>,
    #[serde(serialize_with = "format::number")]
    pub dist_projection_m: Option<f64>,
    #[serde(serialize_with = "format::number")]
    pub learning_gain: Option<f64>,
    pub evaluations: usize,
    /// Whether it is in the population after selection.
    pub survived: bool,
    #[serde(default)]
    pub age: Option<u32>,
    #[serde(default)]
    pub infancies: Option<usize>,
    /// Each infancy's fitness, `;` between, in the order learned; scratch ones apart.
    #[serde(default)]
    pub infancy_fitness: String,
    #[serde(default)]
    pub scratch_fitness: String,
    /// The greatest less the least of the infancies selection reads.
    #[serde(serialize_with = "format::number", default)]
    pub infancy_spread: Option<f64>,
    #[serde(default, skip_serializing)]
    pub rung: Option<usize>,
    #[serde(default, skip_serializing)]
    pub rung_fitness: Option<String>,
    #[serde(default, skip_serializing)]
    pub rung_evaluations: Option<usize>,
}

/// Issue 43's columns of [`BodyRow`]: the last rung a body learned (the full infancy is rung
/// `rungs.len()`), its fitness in each cheap rung (`;` between) and their evaluations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BodyRungs {
    pub rung: usize,
    pub rung_fitness: String,
    pub rung_evaluations: usize,
}

impl BodyRow {
    pub const HEADER: &'static str = "generation,id,born,parent1,parent2,operator,modules,hinges,limbs,extremities,symmetry,coverage,proportion,fitness,delta_deg,dist_projection_m,learning_gain,evaluations,survived,age,infancies,infancy_fitness,scratch_fitness,infancy_spread";
    pub const RUNGS: &'static str = ",rung,rung_fitness,rung_evaluations";

    /// Issue 43's columns, where the row has them.
    pub fn rungs(&self) -> Option<BodyRungs> {
        Some(BodyRungs {
            rung: self.rung?,
            rung_fitness: self.rung_fitness.clone().unwrap_or_default(),
            rung_evaluations: self.rung_evaluations?,
        })
    }
}

/// A row of an evolution's `generations.csv`: the population after one generation's
/// selection. Evolutions before issue 34 lack the last three columns; issue 43's
/// (`simulated_seconds`, `rung_bodies`) are written only with rungs or a simulated-time
/// budget ([`EvolutionSpent`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvolutionRow {
    pub generation: u32,
    /// Of the population after selection; empty if none has a fitness.
    #[serde(serialize_with = "format::number")]
    pub best_fitness: Option<f64>,
    #[serde(serialize_with = "format::number")]
    pub mean_fitness: Option<f64>,
    pub best_body: Option<u32>,
    pub population: usize,
    pub newborns: usize,
    pub newborns_without_fitness: usize,
    pub evaluations: usize,
    #[serde(serialize_with = "format::display")]
    pub wall_seconds: f64,
    #[serde(default)]
    pub distinct_layouts: Option<usize>,
    /// Infancy runs (on every target) this generation, and how many survivors learned again.
    #[serde(default)]
    pub infancies: Option<usize>,
    #[serde(default)]
    pub remeasured: Option<usize>,
    #[serde(default, skip_serializing)]
    pub simulated_seconds: Option<f64>,
    #[serde(default, skip_serializing)]
    pub rung_bodies: Option<String>,
}

/// Issue 43's columns of [`EvolutionRow`]: the seconds simulated so far, and the bodies that
/// finished each rung this generation (`;` between, the full infancy last).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvolutionSpent {
    #[serde(serialize_with = "format::display")]
    pub simulated_seconds: f64,
    pub rung_bodies: String,
}

impl EvolutionRow {
    pub const HEADER: &'static str = "generation,best_fitness,mean_fitness,best_body,population,newborns,newborns_without_fitness,evaluations,wall_seconds,distinct_layouts,infancies,remeasured";
    pub const SPENT: &'static str = ",simulated_seconds,rung_bodies";

    /// Issue 43's columns, where the row has them.
    pub fn spent(&self) -> Option<EvolutionSpent> {
        Some(EvolutionSpent {
            simulated_seconds: self.simulated_seconds?,
            rung_bodies: self.rung_bodies.clone().unwrap_or_default(),
        })
    }

    /// The bodies that finished each rung, the full infancy last; None without the column,
    /// or where a count is not a number.
    pub fn rung_counts(&self) -> Option<Vec<usize>> {
        let text = self.rung_bodies.as_ref()?;
        text.split(';').map(|n| n.trim().parse().ok()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn written(rows: &[DispatchRow]) -> String {
        let mut w = writer(Vec::new());
        for row in rows {
            w.serialize(row).unwrap();
        }
        String::from_utf8(w.into_inner().unwrap()).unwrap()
    }

    #[test]
    fn a_dispatch_row_is_written_as_before_and_reads_back() {
        let rows = vec![
            DispatchRow {
                generation: 3,
                individual: 7,
                attempt: 1,
                worker: "n1-4117".into(),
                outcome: "accepted".into(),
                wall_seconds: Some(0.43216),
                cpu_seconds: Some(1.0),
            },
            DispatchRow {
                generation: 3,
                individual: 8,
                attempt: 0,
                worker: String::new(),
                outcome: "requeued: the \"worker\" left, its link closed".into(),
                wall_seconds: None,
                cpu_seconds: None,
            },
        ];
        let text = written(&rows);
        assert_eq!(
            text,
            "3,7,1,n1-4117,\"accepted\",0.4322,1.0000\n3,8,0,,\"requeued: the 'worker' left, its link closed\",,\n"
        );
        let back: Vec<DispatchRow> =
            read(format!("{}\n{text}", DispatchRow::HEADER).as_bytes(), Path::new("d.csv"))
                .unwrap();
        assert_eq!(back[1].outcome, "requeued: the 'worker' left, its link closed");
        assert_eq!(back[0].wall_seconds, Some(0.4322));
        assert_eq!(written(&back), text, "read and written again, the same bytes");
        let bad = read::<DispatchRow>(
            format!("{}\n1,2,x,w,\"a\",,\n", DispatchRow::HEADER).as_bytes(),
            Path::new("d.csv"),
        )
        .unwrap_err()
        .to_string();
        assert!(bad.contains("d.csv, line 2, column attempt: \"x\""), "{bad}");
    }
}
