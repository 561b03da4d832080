//! `coordinator evolve`: bodies that evolve, each newborn learning in its infancy.

use super::args::{ClusterArgs, DashboardArgs, LearnerArgs, Shorter};
use super::bars::Stop;
use anyhow::{Context, bail};
use clap::Args;
use cluster::ClusterStatus;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use learn::body::{Aggregate, EvolutionSettings, Promote, Reads, Rung, Selection, by_name};
use runs::config::{EvaluationConfig, LearnerName};
use runs::evolve::{EvolveConfig, EvolveObserver, GenerationRow, Inheritance};
use runs::run::pool::{Observer, PlannedRun};
use runs::run::{GenerationSummary, Progress, RunOutcome};
use std::path::PathBuf;
use std::process::ExitCode;

/// `coordinator evolve`: see its help.
#[derive(Args)]
pub(super) struct EvolveArgs {
    /// Target direction(s) in degrees; a body learns once per target, and its fitness is the
    /// mean of what it learned.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', required = true)]
    target: Vec<f64>,
    /// μ: the bodies that survive each generation, and the random bodies of generation 0
    /// [default: 20].
    #[arg(long)]
    bodies: Option<usize>,
    /// λ: the newborns of each later generation [default: 10].
    #[arg(long)]
    offspring: Option<usize>,
    /// Generations, counting the random bodies as generation 0 [default: 15: the initial
    /// bodies and 14 generations of newborns].
    #[arg(long)]
    body_generations: Option<u32>,
    /// At most this many evaluations in all, every infancy counted: the evolution ends after
    /// the last generation that fits [default: 0, no bound but --body-generations].
    #[arg(long)]
    max_evaluations: Option<usize>,
    /// Infancies each newborn learns, with independent seeds; its fitness aggregates them
    /// (--aggregate) [default: 1].
    #[arg(long)]
    infancies: Option<usize>,
    /// How a body's infancies make its fitness: mean, or quantile (--quantile, a lower one
    /// favours bodies that learn well every time) [default: mean].
    #[arg(long, value_parser = by_name::<Aggregate>)]
    aggregate: Option<Aggregate>,
    /// The quantile of --aggregate quantile [default: 0.25].
    #[arg(long)]
    quantile: Option<f64>,
    /// Re-measure survivors: each generation a survivor learns once more with a fresh seed,
    /// until its fitness is read from this many infancies [default: 0, never].
    #[arg(long)]
    remeasure_cap: Option<usize>,
    /// Re-measure only the fittest this many survivors a generation [default: 0, all under
    /// the cap].
    #[arg(long)]
    remeasure_best: Option<usize>,
    /// Lamarckian: each newborn also learns once from scratch, beside its inherited infancies.
    #[arg(long)]
    scratch_infancy: bool,
    /// Lamarckian: which infancies selection reads: inherited, scratch (needs
    /// --scratch-infancy) or all [default: inherited].
    #[arg(long, value_parser = by_name::<Reads>)]
    selection_reads: Option<Reads>,
    /// Survivor selection: plus, (μ + λ) on fitness; age_fitness, the Pareto fronts of
    /// fitness and age (generations since birth), which protects newborns [default: plus].
    #[arg(long, value_parser = by_name::<Selection>)]
    selection: Option<Selection>,
    /// A newborn whose layout equals a living body's is bred again.
    #[arg(long)]
    distinct: bool,
    /// Evaluations of each newborn's learner, per target (its infancy; with --rung, the last
    /// rung).
    #[arg(long, default_value_t = 50)]
    infancy_evaluations: usize,
    /// A cheap rung before the full infancy, as EVALUATIONSxSECONDS (`10x20`: 10 evaluations
    /// of 20 s, from scratch). Every newborn learns the first rung; the fittest --promote of
    /// each rung's bodies learn the next, and the full infancy (--infancy-evaluations of
    /// --duration) last. A generation breeds enough newborns that --offspring (generation 0:
    /// --bodies) finish it; only those can survive. Repeatable, cheapest first [default:
    /// none, every newborn learns the full infancy].
    #[arg(long = "rung", value_name = "NxSECONDS", value_parser = Rung::parse)]
    rungs: Vec<Rung>,
    /// The share of a rung's bodies that goes on to the next, as a fraction [default with
    /// --rung: 1/3].
    #[arg(long, value_parser = Promote::parse)]
    promote: Option<Promote>,
    /// At most this many hours simulated in all (settling and duration of every evaluation
    /// simulated; a cache hit costs nothing): the evolution ends after the last generation
    /// that fits. Deterministic, unlike CPU time [default: no bound].
    #[arg(long, conflicts_with = "max_simulated_seconds")]
    max_simulated_hours: Option<f64>,
    /// --max-simulated-hours in seconds, for an exact bound (122000: 2,000 evaluations of
    /// 60 s and 1 s of settling).
    #[arg(long)]
    max_simulated_seconds: Option<f64>,
    /// What a newborn's learner starts from: darwinian, from scratch (only the body is
    /// inherited); lamarckian, from what its fitter parent learned: the parent's best
    /// controllers on the same target, mapped onto the child's hinges by their places in the
    /// tree, are its first evaluations; with HyperNEAT, the child's first generation is the
    /// parent's CPPNs (its champions, then the generation it had bred next).
    #[arg(long, value_enum, default_value = "darwinian")]
    inheritance: Inheritance,
    /// Lamarckian: how many of the parent's best controllers (HyperNEAT: champion CPPNs) the
    /// child evaluates first (counted in its budget; a run keeps its best three).
    #[arg(long, default_value_t = 3)]
    inherited_samples: usize,
    /// The evolution's one seed (bodies, and every infancy's seed, derived per body and target).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Seconds per evaluation after settling (default: the sim profile's, 60).
    #[arg(long)]
    duration: Option<f64>,
    /// The learner of every infancy: default bo (without --config), the most sample-efficient
    /// of the five in docs/results/learners. Also: `--set evolution.KEY=VALUE` changes the
    /// body evolution's settings (e.g. evolution.crossover_rate=0.3,
    /// evolution.operators.limits.max_modules=12).
    #[command(flatten)]
    settings: LearnerArgs,
    /// The evolution's folder: evolve.toml, evolution.bin, bodies.csv, generations.csv,
    /// infancy/ (a run folder per newborn and target) and best/.
    #[arg(long)]
    out: PathBuf,
    /// Continue the evolution in OUT from its checkpoint (and each infancy from its own): the
    /// result is the same as an evolution never interrupted.
    #[arg(long)]
    resume: bool,
    /// Simulate every evaluation (see `run --no-cache`).
    #[arg(long)]
    no_cache: bool,
    #[command(flatten)]
    cluster: ClusterArgs,
    #[command(flatten)]
    dashboard: DashboardArgs,
}

pub(super) fn evolve(args: EvolveArgs, stop: &Stop) -> anyhow::Result<ExitCode> {
    let mut evolution = evolution_settings(&args)?;
    let mut settings = args.settings;
    if settings.learner.is_none() && settings.config.is_none() {
        settings.learner = Some(LearnerName::INFANCY);
    }
    let (experiment, profile) = settings.resolve(&Shorter::duration_only(args.duration), &mut |assignment, rest| match assignment.split_once('.') {
        Some(("evolution", _)) => {
            evolution = protocol::settings::set(&evolution, rest).map_err(anyhow::Error::msg)?;
            Ok(())
        }
        _ => bail!("`--set {assignment}`: the key starts with experiment., profile. or evolution. (e.g. evolution.crossover_rate=0.3)"),
    })?;
    let config = EvolveConfig {
        seed: args.seed,
        targets: args.target,
        infancy_evaluations: args.infancy_evaluations,
        inheritance: args.inheritance,
        inherited_samples: args.inherited_samples,
        evolution,
        experiment,
        profile,
        evaluation: EvaluationConfig { cache: !args.no_cache },
    };
    config.validate().context("the evolve config")?;
    let name = args.out.file_name().map_or("evolve".into(), |n| n.to_string_lossy().into_owned());
    let backend = args.cluster.backend(&name)?;
    let stop = stop.flag()?;
    let infancy = config.infancy_experiment();
    eprintln!(
        "coordinator: evolving {} bodies (+{} a generation) over {} generations{}, {} learning {} evaluations per body and target, targets {:?}, seed {} -> {}",
        config.evolution.bodies,
        config.evolution.offspring,
        config.evolution.body_generations,
        match (config.evolution.max_evaluations, config.evolution.max_simulated_seconds) {
            (0, 0.0) => String::new(),
            (0, s) => format!(" or {:.1} simulated hours, whichever ends first", s / 3600.0),
            (n, 0.0) => format!(" or {n} evaluations, whichever ends first"),
            (n, s) => format!(
                " or {n} evaluations or {:.1} simulated hours, whichever ends first",
                s / 3600.0
            ),
        },
        infancy.learner.title(),
        config.infancy_evaluations,
        config.targets,
        config.seed,
        args.out.display()
    );
    if config.evolution.screened() {
        let e = &config.evolution;
        let ladder: Vec<String> = e.rungs.iter().map(|r| r.to_string()).collect();
        eprintln!(
            "coordinator: rungs {} then the full infancy ({}x{}), promoting {} of each: {} newborns a generation learn the first rung",
            ladder.join(", "),
            config.infancy_evaluations,
            config.profile.timing.duration_seconds,
            String::from(e.promote.expect("validated")),
            e.newborns(1)
        );
    }
    let bars = EvolveBars::new(config.evolution.body_generations);
    let pool = backend.start()?;
    let page = args.dashboard.start(&args.out, &pool)?;
    let outcome = runs::evolve::evolve(&config, &args.out, &pool, &bars, &stop, args.resume);
    pool.shutdown();
    bars.finish();
    drop(page);
    let outcome = outcome?;
    // The figures are drawn from what the evolution wrote, as `coordinator report` draws them.
    if runs::evolve::read(&args.out)?.1.is_some() {
        let figures = report::evolution::write(&args.out).context("the evolution's figures")?;
        println!(
            "  figures: {}/fitness.png, descriptors.png, bodies.png, lineage.png",
            figures.display()
        );
    }
    match outcome.best {
        Some((id, fitness)) if outcome.interrupted => println!(
            "stopped after {} generations, {} evaluations; best body so far b{id:05}, learned fitness {fitness:.4}; --resume continues",
            outcome.generations, outcome.evaluations
        ),
        Some((id, fitness)) => println!(
            "{} generations, {} evaluations; best body b{id:05}, learned fitness {fitness:.4} -> {}",
            outcome.generations,
            outcome.evaluations,
            args.out.join("best").display()
        ),
        None => println!(
            "{} generations, {} evaluations; no body has a fitness yet",
            outcome.generations, outcome.evaluations
        ),
    }
    Ok(if outcome.interrupted { ExitCode::from(130) } else { ExitCode::SUCCESS })
}

/// The body evolution's settings: on --resume, the stored evolution's, so an evolution
/// resumes with the command that started it even where a default has changed since (the
/// body limits, issue 34); else the defaults; then what the flags give.
fn evolution_settings(args: &EvolveArgs) -> anyhow::Result<EvolutionSettings> {
    let mut e = if args.resume && runs::evolve::is_evolution(&args.out) {
        runs::evolve::read_config(&args.out)?.evolution
    } else {
        EvolutionSettings::default()
    };
    let set = |field: &mut usize, value: Option<usize>| value.into_iter().for_each(|v| *field = v);
    set(&mut e.bodies, args.bodies);
    set(&mut e.offspring, args.offspring);
    set(&mut e.max_evaluations, args.max_evaluations);
    set(&mut e.infancies, args.infancies);
    set(&mut e.remeasure_cap, args.remeasure_cap);
    set(&mut e.remeasure_best, args.remeasure_best);
    e.body_generations = args.body_generations.unwrap_or(e.body_generations);
    e.aggregate = args.aggregate.unwrap_or(e.aggregate);
    e.quantile = args.quantile.unwrap_or(e.quantile);
    e.selection_reads = args.selection_reads.unwrap_or(e.selection_reads);
    e.selection = args.selection.unwrap_or(e.selection);
    e.scratch_infancy |= args.scratch_infancy;
    e.distinct |= args.distinct;
    if !args.rungs.is_empty() {
        e.rungs = args.rungs.clone();
    }
    e.promote = args
        .promote
        .or(e.promote)
        .or((!e.rungs.is_empty()).then_some(Promote { numerator: 1, denominator: 3 }));
    if let Some(hours) = args.max_simulated_hours {
        if !(hours.is_finite() && hours >= 0.0) {
            bail!("--max-simulated-hours {hours}: expected a number of hours, 0 for no bound");
        }
        e.max_simulated_seconds = hours * 3600.0;
    }
    if let Some(seconds) = args.max_simulated_seconds {
        if !(seconds.is_finite() && seconds >= 0.0) {
            bail!(
                "--max-simulated-seconds {seconds}: expected a number of seconds, 0 for no bound"
            );
        }
        e.max_simulated_seconds = seconds;
    }
    Ok(e)
}

/// `coordinator random-body`: see its help.
#[derive(Args)]
pub(super) struct RandomBodyArgs {
    /// The seed of the body.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// At most this many modules, the core included (the default admits every hand-made robot).
    #[arg(long, default_value_t = 33)]
    max_modules: usize,
    /// At most this many hinges.
    #[arg(long, default_value_t = 16)]
    max_hinges: usize,
    /// Where to write the robot file (JSON), which `worker simulate` and `coordinator run` take.
    #[arg(long)]
    out: PathBuf,
}

pub(super) fn random_body(args: RandomBodyArgs) -> anyhow::Result<ExitCode> {
    use learn::body::{BodyLimits, BodyOperators, Descriptors};
    let operators = BodyOperators {
        limits: BodyLimits { max_modules: args.max_modules, max_hinges: args.max_hinges },
        ..Default::default()
    };
    operators.validate().map_err(anyhow::Error::msg)?;
    let geometry = protocol::Geometry::default();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(args.seed);
    let tree = operators.random(&geometry, &mut rng)?;
    let name = args.out.file_stem().map_or("random".into(), |s| s.to_string_lossy().into_owned());
    let body = tree.to_body(&name);
    let layout = tree.check(&operators.limits, &geometry).map_err(|e| anyhow::anyhow!("{e}"))?;
    protocol::files::write_atomic(&args.out, &protocol::robot_file::to_json(&body))
        .with_context(|| format!("writing {}", args.out.display()))?;
    let d = Descriptors::of(&tree, &layout);
    println!(
        "{}: {} modules, {} hinges, {} limbs, {} extremities, symmetry {:.2}, coverage {:.2}, proportion {:.2}",
        args.out.display(),
        d.modules,
        d.hinges,
        d.limbs,
        d.extremities,
        d.symmetry,
        d.coverage,
        d.proportion
    );
    Ok(ExitCode::SUCCESS)
}

/// The generations, the infancies' batches, and the cluster.
struct EvolveBars {
    generations: ProgressBar,
    batches: ProgressBar,
    cluster: ProgressBar,
}

impl EvolveBars {
    fn new(generations: u32) -> EvolveBars {
        let multi = MultiProgress::new();
        let bar = multi.add(ProgressBar::new(generations as u64));
        bar.set_style(ProgressStyle::with_template("body generation {pos:>3}/{len} [{bar:25}] {elapsed_precise} ETA {eta_precise}  {msg}").expect("a valid template").progress_chars("=> "));
        let batches = multi.add(ProgressBar::new_spinner());
        batches.set_style(
            ProgressStyle::with_template("  infancy batches done {pos}  {msg}")
                .expect("a valid template"),
        );
        let cluster = multi.add(ProgressBar::new_spinner());
        cluster.set_style(ProgressStyle::with_template("  {msg}").expect("a valid template"));
        EvolveBars { generations: bar, batches, cluster }
    }

    fn finish(&self) {
        self.generations.finish();
        self.batches.finish();
        self.cluster.finish();
    }
}

struct BatchTick(ProgressBar);

impl Progress for BatchTick {
    fn generation(&mut self, _summary: &GenerationSummary, _best_ever: f64) {
        self.0.inc(1);
    }
}

impl Observer for EvolveBars {
    fn run(&self, _index: usize) -> Box<dyn Progress + '_> {
        Box::new(BatchTick(self.batches.clone()))
    }

    fn finished(&self, run: &PlannedRun, outcome: &RunOutcome) -> anyhow::Result<()> {
        report::draw_run(run, outcome)
    }

    fn cluster(&self, s: &ClusterStatus) {
        self.cluster.set_message(format!(
            "workers {} ({} slots)  busy {}  queued {}  {:.1} evaluations/s  done {}",
            s.workers, s.slots, s.busy, s.queued, s.per_second, s.completed
        ));
    }
}

impl EvolveObserver for EvolveBars {
    fn best(&self, best: &std::path::Path, infancy_best: &std::path::Path) -> anyhow::Result<()> {
        report::viewer::write(infancy_best, Some(&best.join("viewer.html")))
            .with_context(|| format!("the replay page of {}", infancy_best.display()))?;
        Ok(())
    }

    fn learning(&self, generation: u32, newborns: usize) {
        self.generations.set_position(generation as u64);
        self.batches.set_message(format!("generation {generation}: {newborns} newborns learning"));
    }

    fn generation(&self, row: &GenerationRow) {
        self.generations.set_position(row.generation as u64 + 1);
        self.generations.set_message(format!(
            "best {:.4} (b{:05})  mean {:.4}  population {}  newborns without fitness {}  evaluations {}",
            row.best_fitness,
            row.best_body.unwrap_or(0),
            row.mean_fitness,
            row.population,
            row.newborns_without_fitness,
            row.evaluations
        ));
    }
}
