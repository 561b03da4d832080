//! The report's table: per robot × target, each run's best individual (fitness, δ,
//! distProjection, speed, lengthTra) as mean ± sd over the repeats (`summary.md`/`.csv`).

use runs::run::Champion;
use std::fmt::Write as _;

/// The mean of `values`; NaN for none.
pub fn mean(values: impl IntoIterator<Item = f64>) -> f64 {
    let (sum, n) = values.into_iter().fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n as f64
}

/// Mean and sample standard deviation (0 for one value).
fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = mean(values.iter().copied());
    let var = if values.len() > 1 {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// The best individual of one run, in the table's units.
pub(super) struct Best {
    fitness: f64,
    delta_deg: f64,
    dist_projection: f64,
    speed: f64,
    length_tra: f64,
}

impl Best {
    pub(super) fn of(c: &Champion, duration_seconds: f64) -> Best {
        let f = c.result.fitness.expect("champions are valid");
        Best {
            fitness: f.fitness,
            delta_deg: f.delta.to_degrees(),
            dist_projection: f.dist_projection,
            speed: f.dist_projection / duration_seconds,
            length_tra: f.length_tra,
        }
    }
}

pub(super) struct TableRow {
    pub(super) robot: String,
    pub(super) target: f64,
    pub(super) bests: Vec<Best>,
    /// Runs planned for this robot and target.
    pub(super) of: usize,
}

/// A column of the summary: its title, its value and its decimals.
pub(super) type Column = (&'static str, fn(&Best) -> f64, usize);

pub(super) const COLUMNS: [Column; 5] = [
    ("best fitness", |b| b.fitness, 4),
    ("δ (°)", |b| b.delta_deg, 1),
    ("distProjection (m)", |b| b.dist_projection, 3),
    ("speed (m/s)", |b| b.speed, 4),
    ("lengthTra (m)", |b| b.length_tra, 3),
];

fn stats(row: &TableRow) -> Vec<Option<(f64, f64)>> {
    COLUMNS
        .iter()
        .map(|(_, f, _)| {
            (!row.bests.is_empty()).then(|| mean_sd(&row.bests.iter().map(f).collect::<Vec<_>>()))
        })
        .collect()
}

/// The row's columns as "mean ± sd" at each column's precision, "value (n = 1)" for a single
/// run, or "–" without data.
pub(super) fn formatted(row: &TableRow) -> Vec<String> {
    stats(row)
        .into_iter()
        .zip(COLUMNS)
        .map(|(st, (_, _, digits))| match st {
            None => "–".to_string(),
            // One repeat has no spread: say so rather than print a standard deviation of 0.
            Some((m, _)) if row.bests.len() == 1 => format!("{m:.digits$} (n = 1)"),
            Some((m, sd)) => format!("{m:.digits$} ± {sd:.digits$}"),
        })
        .collect()
}

pub(super) fn table_csv(rows: &[TableRow]) -> String {
    let mut s = String::from(
        "robot,target_deg,runs,of,best_fitness_mean,best_fitness_sd,delta_deg_mean,delta_deg_sd,dist_projection_mean,dist_projection_sd,speed_mean,speed_sd,length_tra_mean,length_tra_sd\n",
    );
    for r in rows {
        let _ = write!(s, "{},{},{},{}", r.robot, r.target, r.bests.len(), r.of);
        for st in stats(r) {
            match st {
                Some((m, sd)) => {
                    let _ = write!(s, ",{m},{sd}");
                }
                None => s.push_str(",,"),
            }
        }
        s.push('\n');
    }
    s
}

pub(super) fn table_markdown(rows: &[TableRow]) -> String {
    let mut s = String::from("| robot | target | runs |");
    for (name, _, _) in COLUMNS {
        let _ = write!(s, " {name} |");
    }
    s.push_str("\n|---|---|---|");
    s.push_str(&"---|".repeat(COLUMNS.len()));
    s.push('\n');
    for r in rows {
        let _ = write!(s, "| {} | {:+}° | {}/{} |", r.robot, r.target, r.bests.len(), r.of);
        for cell in formatted(r) {
            let _ = write!(s, " {cell} |");
        }
        s.push('\n');
    }
    s.push_str("\nMean ± sample standard deviation over the repeats, of each run's best individual; speed is distProjection over the evaluation's duration.\n");
    s
}
