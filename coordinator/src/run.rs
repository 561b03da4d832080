//! One learning run and its folder: `config.toml`, `body.json`, `generations.csv`,
//! `evaluations.csv`, `best/` and the figures.

use crate::config::ExperimentConfig;
use crate::evaluator::Evaluator;
use crate::genome::Genome;
use crate::population::{Generation, Making, Population};
use crate::substrate::Substrate;
use anyhow::{Context, bail};
use protocol::{Body, CpgParams, EvaluationRequest, EvaluationResult, Layout, Sample, SimProfile, Validity};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Everything a run used: written as `config.toml`, read back by `replay`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The robot's name; the body itself is in `body.json` beside this file.
    pub robot: String,
    /// Target angle (degrees, + to the robot's left).
    pub target_deg: f64,
    /// The one seed of the run.
    pub seed: u64,
    pub experiment: ExperimentConfig,
    pub profile: SimProfile,
}

/// The summary of one generation: a `generations.csv` row.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationSummary {
    pub generation: u32,
    pub best_fitness: f64,
    pub mean_fitness: f64,
    pub median_fitness: f64,
    pub best_delta_deg: f64,
    /// The population's mean δ: the paper's Fig. 4 quantity.
    pub mean_delta_deg: f64,
    pub best_dist_projection: f64,
    pub best_length_tra: f64,
    /// The share of evaluations that are movers (see [`EvaluationFacts`]).
    pub mover_share: f64,
    /// The mean δ over movers only.
    pub mean_delta_deg_movers: f64,
    /// The mean of (child's fitness − its first parent's), over the children that are not
    /// elites and whose parent and own evaluations were valid: what breeding does to fitness.
    pub mean_child_minus_parent: f64,
    /// The mean number of oscillating hinges per individual.
    pub mean_oscillating_hinges: f64,
    pub species: usize,
    pub evaluations: usize,
    pub wall_seconds: f64,
}

const GENERATION_HEADER: &str = "generation,best_fitness,mean_fitness,median_fitness,best_delta_deg,mean_delta_deg,best_dist_projection_m,best_length_tra_m,mover_share,mean_delta_deg_movers,mean_child_minus_parent,mean_oscillating_hinges,species,evaluations,wall_seconds";

/// What is measured of one evaluation beyond its fitness, for the CSVs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvaluationFacts {
    /// |T1 − T0| of the core on the ground plane (m); NaN for an invalid evaluation.
    pub displacement: f64,
    /// Whether the displacement reaches `diagnostics.mover_displacement_m`.
    pub mover: bool,
    /// Hinges whose commanded angle oscillates over the second half (`worker::oscillation`).
    pub oscillating_hinges: usize,
}

impl EvaluationFacts {
    /// The facts of every individual of a generation.
    pub fn of(g: &Generation, body: &Body, layout: &Layout, config: &RunConfig) -> Vec<EvaluationFacts> {
        let threshold = config.experiment.diagnostics.mover_displacement_m;
        g.results
            .iter()
            .zip(&g.params)
            .map(|(r, params)| {
                let displacement = match (r.fitness, r.trajectory.first(), r.trajectory.last()) {
                    (Some(_), Some(a), Some(b)) => (b.x - a.x).hypot(b.y - a.y),
                    _ => f64::NAN,
                };
                let oscillating_hinges = worker::oscillation::oscillating_hinges(body, layout, params, &config.profile);
                EvaluationFacts { displacement, mover: displacement >= threshold, oscillating_hinges }
            })
            .collect()
    }
}

impl GenerationSummary {
    /// Summarises a generation. Means and the median are over valid evaluations; the best is
    /// the fittest individual (NaN figures if none was valid).
    pub fn of(g: &Generation, facts: &[EvaluationFacts], evaluations: usize, wall_seconds: f64) -> Self {
        let valid: Vec<&protocol::Fitness> = g.results.iter().filter_map(|r| r.fitness.as_ref()).collect();
        let mut fit: Vec<f64> = valid.iter().map(|f| f.fitness).collect();
        fit.sort_by(f64::total_cmp);
        let median = worker::bench::median(fit.clone());
        let best = g.results[g.best()].fitness;
        let movers: Vec<&protocol::Fitness> = g.results.iter().zip(facts).filter(|(_, f)| f.mover).filter_map(|(r, _)| r.fitness.as_ref()).collect();
        let gains = g.results.iter().zip(&g.origins).filter(|(_, o)| !matches!(o.making, Making::Initial | Making::Elite)).filter_map(|(r, o)| {
            let child = r.fitness?.fitness;
            o.parent_fitness.is_finite().then(|| child - o.parent_fitness)
        });
        GenerationSummary {
            generation: g.number,
            best_fitness: best.map_or(f64::NAN, |f| f.fitness),
            mean_fitness: mean(fit.iter().copied()),
            median_fitness: median,
            best_delta_deg: best.map_or(f64::NAN, |f| f.delta.to_degrees()),
            mean_delta_deg: mean(valid.iter().map(|f| f.delta.to_degrees())),
            best_dist_projection: best.map_or(f64::NAN, |f| f.dist_projection),
            best_length_tra: best.map_or(f64::NAN, |f| f.length_tra),
            mover_share: facts.iter().filter(|f| f.mover).count() as f64 / facts.len().max(1) as f64,
            mean_delta_deg_movers: mean(movers.iter().map(|f| f.delta.to_degrees())),
            mean_child_minus_parent: mean(gains),
            mean_oscillating_hinges: mean(facts.iter().map(|f| f.oscillating_hinges as f64)),
            species: g.species,
            evaluations,
            wall_seconds,
        }
    }

    fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3}\n",
            self.generation,
            self.best_fitness,
            self.mean_fitness,
            self.median_fitness,
            self.best_delta_deg,
            self.mean_delta_deg,
            self.best_dist_projection,
            self.best_length_tra,
            self.mover_share,
            self.mean_delta_deg_movers,
            self.mean_child_minus_parent,
            self.mean_oscillating_hinges,
            self.species,
            self.evaluations,
            self.wall_seconds
        )
    }
}

/// The mean of some numbers; NaN for none.
fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// An individual worth keeping: one of the best seen so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Champion {
    pub generation: u32,
    pub individual: usize,
    pub genome: Genome,
    pub controller: CpgParams,
    pub result: EvaluationResult,
}

impl Champion {
    pub fn fitness(&self) -> f64 {
        self.result.score()
    }
}

/// What a finished (or stopped) run reports.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    pub summaries: Vec<GenerationSummary>,
    /// The best three individuals seen, best first.
    pub champions: Vec<Champion>,
    /// Whether the run was stopped before its last generation.
    pub interrupted: bool,
}

/// Hooks for showing progress; the library itself prints nothing.
pub trait Progress {
    fn generation(&mut self, _summary: &GenerationSummary, _best_ever: f64) {}
}

impl Progress for () {}

/// The file a run resumes from.
pub const CHECKPOINT: &str = "checkpoint.bin";
// /2: descent (origins) in the population and the new summary columns. /3: what each
// mutant's mutation changed (`Origin::mutation`); /2 is still read.
const CHECKPOINT_MAGIC: &[u8] = b"dirloco-checkpoint/3\n";
const CHECKPOINT_MAGIC_V2: &[u8] = b"dirloco-checkpoint/2\n";

/// Everything a run needs to continue exactly where it stopped: written after every
/// generation (atomically: a temporary file, then a rename), postcard after a magic line, so
/// every float and the generator's state come back bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Generations evaluated and written to the CSVs.
    pub done: u32,
    /// The learner's state for generation `done`: genomes, RNG, innovations, species.
    pub population: Population,
    pub summaries: Vec<GenerationSummary>,
    pub champions: Vec<Champion>,
    pub evaluations: usize,
    /// Wall seconds the run had taken when the checkpoint was written.
    pub wall_seconds: f64,
}

impl Checkpoint {
    fn write(&self, path: &Path) -> anyhow::Result<()> {
        let mut bytes = CHECKPOINT_MAGIC.to_vec();
        bytes.extend(postcard::to_stdvec(self).context("encoding the checkpoint")?);
        worker::output::write_atomic_bytes(path, &bytes).with_context(|| format!("writing {}", path.display()))
    }

    /// Reads a checkpoint; None if there is none.
    pub fn read(path: &Path) -> anyhow::Result<Option<Checkpoint>> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        let damaged = || format!("{} is damaged", path.display());
        if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC) {
            return Ok(Some(postcard::from_bytes(body).with_context(damaged)?));
        }
        if let Some(body) = bytes.strip_prefix(CHECKPOINT_MAGIC_V2) {
            let old: CheckpointV2 = postcard::from_bytes(body).with_context(damaged)?;
            return Ok(Some(Checkpoint {
                done: old.done,
                population: old.population.into(),
                summaries: old.summaries,
                champions: old.champions,
                evaluations: old.evaluations,
                wall_seconds: old.wall_seconds,
            }));
        }
        bail!("{} is not a dirloco checkpoint of a version this coordinator reads (2 or 3)", path.display())
    }
}

/// Version 2 of the checkpoint: the same but for the population's origins.
#[derive(Deserialize)]
struct CheckpointV2 {
    done: u32,
    population: crate::population::legacy::PopulationV2,
    summaries: Vec<GenerationSummary>,
    champions: Vec<Champion>,
    evaluations: usize,
    wall_seconds: f64,
}

/// Runs the experiment of `config` on `body`, writing into `out` as it goes. `stop` is checked
/// between generations: when set, the run ends after the generation in flight and keeps what
/// is done.
pub fn run(
    config: &RunConfig,
    body: &Body,
    out: &Path,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
    stop: &AtomicBool,
) -> anyhow::Result<RunOutcome> {
    drive(config, body, out, evaluator, progress, stop, None)
}

/// Continues the run in `out` from its last checkpoint (or starts it, if it never finished a
/// generation). The result is the same, bit for bit, as a run never interrupted. A `config`
/// that differs from the one stored in `out` is refused, naming the first difference.
pub fn resume(
    config: &RunConfig,
    body: &Body,
    out: &Path,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
    stop: &AtomicBool,
) -> anyhow::Result<RunOutcome> {
    let stored_path = out.join("config.toml");
    let Ok(stored_text) = std::fs::read_to_string(&stored_path) else {
        return drive(config, body, out, evaluator, progress, stop, None);
    };
    // Read as a config first, so that a key added since (whose absence means what the code did
    // then, CouplingWeights::absent) is filled in rather than counted as a difference.
    let stored: RunConfig = toml::from_str(&stored_text).with_context(|| format!("{} is not a run config this coordinator reads", stored_path.display()))?;
    let stored = toml::Value::try_from(&stored)?;
    let given = toml::Value::try_from(config)?;
    if let Some(difference) = first_difference(&stored, &given, "") {
        bail!("cannot resume {}: the config differs from the stored one: {difference}", out.display());
    }
    let checkpoint = Checkpoint::read(&out.join(CHECKPOINT))?;
    drive(config, body, out, evaluator, progress, stop, checkpoint)
}

/// The first key where two configs differ, as `key: stored X, now Y`.
pub fn first_difference(stored: &toml::Value, given: &toml::Value, path: &str) -> Option<String> {
    use toml::Value::Table;
    match (stored, given) {
        (Table(a), Table(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let key = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => first_difference(x, y, &key),
                    (Some(x), None) => Some(format!("{key}: stored {x}, now absent")),
                    (None, Some(y)) => Some(format!("{key}: absent from the stored config, now {y}")),
                    (None, None) => None,
                }
            })
        }
        (a, b) if a == b => None,
        (a, b) => Some(format!("{path}: stored {a}, now {b}")),
    }
}

#[allow(clippy::too_many_arguments)]
fn drive(
    config: &RunConfig,
    body: &Body,
    out: &Path,
    evaluator: &mut dyn Evaluator,
    progress: &mut dyn Progress,
    stop: &AtomicBool,
    checkpoint: Option<Checkpoint>,
) -> anyhow::Result<RunOutcome> {
    config.experiment.validate().map_err(anyhow::Error::msg).context("the experiment config")?;
    config.profile.validate()?;
    let layout = Layout::for_profile(body, &config.profile)?;
    let substrate = Substrate::new(body, &layout, &config.experiment.substrate);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write(&out.join("config.toml"), &toml::to_string(config)?)?;
    write(&out.join("body.json"), &protocol::robot_file::to_json(body))?;
    // Columns are only ever added at the end, so that a run resumed from an older version
    // keeps its rows (padded with empty fields).
    const EVALUATION_HEADER: &str =
        "generation,individual,origin,parent1,parent2,fitness,delta_deg,dist_projection_m,penalty,length_tra_m,displacement_m,oscillating_hinges,valid,reason,mutation";
    let population_size = config.experiment.evolution.population;
    let (mut population, mut summaries, mut champions, mut evaluations, first, wall_before) = match checkpoint {
        None => (Population::new(config.experiment.clone(), config.seed), Vec::new(), Vec::new(), 0, 0, 0.0),
        Some(c) => (c.population, c.summaries, c.champions, c.evaluations, c.done, c.wall_seconds),
    };
    // Rows written after the checkpoint (a crash between the CSVs and the checkpoint) go: the
    // generation is evaluated again, with the same result.
    let mut generations_csv = csv(&out.join("generations.csv"), GENERATION_HEADER, first as usize)?;
    let mut evaluations_csv = csv(&out.join("evaluations.csv"), EVALUATION_HEADER, first as usize * population_size)?;

    let started = std::time::Instant::now();
    let generations = config.experiment.evolution.generations;
    let mut interrupted = false;
    for number in first..generations {
        if stop.load(Ordering::SeqCst) {
            interrupted = true;
            break;
        }
        let request = |controller| EvaluationRequest {
            body: body.clone(),
            controller,
            target_deg: config.target_deg,
            profile: config.profile.clone(),
        };
        let g = population.evaluate(&substrate, request, evaluator)?;
        evaluations += g.results.len();
        let facts = EvaluationFacts::of(&g, body, &layout, config);
        for i in 0..g.results.len() {
            evaluations_csv.write_all(evaluation_row(&g, i, &facts[i]).as_bytes())?;
            if let Validity::Invalid(why) = &g.results[i].validity {
                tracing::info!(run = %out.display(), generation = g.number, individual = i, "invalid evaluation: {why}");
            }
        }
        let wall_seconds = wall_before + started.elapsed().as_secs_f64();
        let summary = GenerationSummary::of(&g, &facts, evaluations, wall_seconds);
        generations_csv.write_all(summary.csv_row().as_bytes())?;
        generations_csv.flush()?;
        evaluations_csv.flush()?;
        keep_champions(&mut champions, &g);
        progress.generation(&summary, champions.first().map_or(f64::NEG_INFINITY, Champion::fitness));
        summaries.push(summary);
        if number + 1 < generations {
            population.advance(&g.fitness);
        }
        Checkpoint {
            done: number + 1,
            population: population.clone(),
            summaries: summaries.clone(),
            champions: champions.clone(),
            evaluations,
            wall_seconds,
        }
        .write(&out.join(CHECKPOINT))?;
    }
    if let Some(best) = champions.first() {
        write_best(&out.join("best"), best)?;
    }
    crate::plots::draw_all(out, &summaries, &champions, config)?;
    Ok(RunOutcome { summaries, champions, interrupted })
}

fn evaluation_row(g: &Generation, i: usize, facts: &EvaluationFacts) -> String {
    let (r, origin) = (&g.results[i], &g.origins[i]);
    let parent = |p: Option<u32>| p.map_or(String::new(), |p| p.to_string());
    let descent = format!("{},{},{}", origin.making.name(), parent(origin.parents[0]), parent(origin.parents[1]));
    let mutation = match (origin.mutation, origin.making) {
        (Some(m), _) => m.name(),
        (None, Making::Mutant | Making::CrossoverMutant) => "unrecorded".to_string(),
        (None, _) => String::new(),
    };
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
        None => format!("{generation},{i},{descent},,,,,,,{},false,{reason},{mutation}\n", facts.oscillating_hinges),
    }
}

/// Keeps the three fittest distinct genomes seen so far (earlier ones win ties). Elites come
/// back every generation with the same result, so a genome already kept is skipped.
fn keep_champions(champions: &mut Vec<Champion>, g: &Generation) {
    for i in 0..g.genomes.len() {
        if g.results[i].fitness.is_none() || champions.iter().any(|c| c.genome == g.genomes[i]) {
            continue;
        }
        champions.push(Champion {
            generation: g.number,
            individual: i,
            genome: g.genomes[i].clone(),
            controller: g.params[i].clone(),
            result: g.results[i].clone(),
        });
    }
    champions.sort_by(|a, b| b.fitness().total_cmp(&a.fitness()).then((a.generation, a.individual).cmp(&(b.generation, b.individual))));
    champions.truncate(3);
}

/// `best/`: the genome, its controller (the JSON `worker simulate --controller` reads), its
/// trajectory and its result.
fn write_best(dir: &Path, best: &Champion) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    write(&dir.join("genome.json"), &(serde_json::to_string_pretty(&best.genome)? + "\n"))?;
    write(&dir.join("controller.json"), &(serde_json::to_string_pretty(&best.controller)? + "\n"))?;
    write(&dir.join("trajectory.csv"), &worker::output::trajectory_csv(&best.result.trajectory))?;
    let f = best.result.fitness.expect("champions are valid");
    let result = serde_json::json!({
        "generation": best.generation,
        "individual": best.individual,
        "fitness": f.fitness,
        "delta": f.delta,
        "delta_deg": f.delta.to_degrees(),
        "dist_projection": f.dist_projection,
        "penalty": f.penalty,
        "length_tra": f.length_tra,
        "fitness_bits": format!("{:016x}", f.fitness.to_bits()),
    });
    write(&dir.join("result.json"), &(serde_json::to_string_pretty(&result)? + "\n"))
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    worker::output::write_atomic(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Opens a CSV for appending after its header and its first `keep` rows (a fresh file when
/// `keep` is 0); a file with fewer rows than that is damaged. Rows under an older header,
/// one that `header` extends by columns at the end, get those columns empty.
fn csv(path: &Path, header: &str, keep: usize) -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
    let mut text = format!("{header}\n");
    if keep > 0 {
        let old = std::fs::read_to_string(path).with_context(|| format!("reading {} to resume", path.display()))?;
        let old_header = old.lines().next().unwrap_or_default();
        let padding = match header.strip_prefix(old_header) {
            Some("") => String::new(),
            Some(added) if added.starts_with(',') => ",".repeat(added.matches(',').count()),
            _ => bail!("{} has the columns `{old_header}`, which this coordinator does not continue: the run folder is damaged or from another version", path.display()),
        };
        let rows: Vec<&str> = old.lines().skip(1).take(keep).collect();
        if rows.len() < keep {
            bail!("{} has {} rows, the checkpoint expects {keep}: the run folder is damaged", path.display(), rows.len());
        }
        text.extend(rows.iter().flat_map(|r| [*r, padding.as_str(), "\n"]));
    }
    write(path, &text)?;
    let f = std::fs::OpenOptions::new().append(true).open(path).with_context(|| format!("opening {}", path.display()))?;
    Ok(std::io::BufWriter::new(f))
}

/// What `replay` found.
#[derive(Clone, Debug)]
pub struct Replay {
    pub stored_fitness: f64,
    pub replayed_fitness: f64,
    pub trajectory_identical: bool,
}

impl Replay {
    pub fn exact(&self) -> bool {
        self.stored_fitness.to_bits() == self.replayed_fitness.to_bits() && self.trajectory_identical
    }
}

/// A run's stored best individual, read back from its folder.
pub struct StoredBest {
    pub config: RunConfig,
    /// The best controller's evaluation, as the run asked for it.
    pub request: EvaluationRequest,
    /// `best/trajectory.csv` as written.
    pub trajectory_csv: String,
}

impl StoredBest {
    /// Reads `config.toml`, `body.json`, `best/controller.json` and `best/trajectory.csv` of
    /// the run in `dir`.
    pub fn read(dir: &Path) -> anyhow::Result<StoredBest> {
        let read = |name: &str| read_in(dir, name);
        let config: RunConfig = toml::from_str(&read("config.toml")?).context("config.toml")?;
        let body = protocol::robot_file::parse(&read("body.json")?, "body.json")?;
        let controller: CpgParams = serde_json::from_str(&read("best/controller.json")?).context("best/controller.json")?;
        let request = EvaluationRequest { body, controller, target_deg: config.target_deg, profile: config.profile.clone() };
        Ok(StoredBest { config, request, trajectory_csv: read("best/trajectory.csv")? })
    }

    /// Whether `trajectory` is the stored one, bit for bit.
    pub fn matches(&self, trajectory: &[Sample]) -> bool {
        worker::output::trajectory_csv(trajectory) == self.trajectory_csv
    }
}

fn read_in(dir: &Path, name: &str) -> anyhow::Result<String> {
    let p: PathBuf = dir.join(name);
    std::fs::read_to_string(&p).with_context(|| format!("reading {} (is {} a run folder?)", p.display(), dir.display()))
}

/// Re-evaluates the stored best controller of the run in `dir`.
pub fn replay(dir: &Path) -> anyhow::Result<Replay> {
    let best = StoredBest::read(dir)?;
    let stored: serde_json::Value = serde_json::from_str(&read_in(dir, "best/result.json")?).context("best/result.json")?;
    let Some(bits) = stored["fitness_bits"].as_str().and_then(|b| u64::from_str_radix(b, 16).ok()) else {
        bail!("best/result.json has no fitness_bits");
    };
    let result = worker::evaluate::evaluate(&best.request)?;
    Ok(Replay { stored_fitness: f64::from_bits(bits), replayed_fitness: result.score(), trajectory_identical: best.matches(&result.trajectory) })
}

/// The core's trajectory from T0, for figures.
pub fn planar(trajectory: &[Sample]) -> Vec<(f64, f64)> {
    trajectory.iter().map(|s| (s.x, s.y)).collect()
}
