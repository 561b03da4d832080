//! `coordinator evolve`: bodies that evolve, each newborn learning in its infancy.

use super::args::DashboardArgs;
use super::bars::Stop;
use anyhow::Context;
use clap::Args;
use cluster::ClusterStatus;
use cluster::backend::BackendSpec;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use runs::evolve::EvolveObserver;
use runs::rows::EvolutionRow;
use runs::run::pool::{Observer, PlannedRun};
use runs::run::{GenerationSummary, Progress, RunOutcome};
use runs::spec::{EvolveSpec, experiment_name};
use std::path::PathBuf;
use std::process::ExitCode;

/// `coordinator evolve`: see its help.
#[derive(Args)]
pub(super) struct EvolveArgs {
    #[command(flatten)]
    pub(super) spec: EvolveSpec,
    #[command(flatten)]
    pub(super) cluster: BackendSpec,
    #[command(flatten)]
    dashboard: DashboardArgs,
}

pub(super) fn evolve(args: EvolveArgs, stop: &Stop) -> anyhow::Result<ExitCode> {
    let EvolveArgs { spec, cluster, dashboard } = args;
    let config = spec.config()?;
    let out = &spec.out;
    let backend = cluster.backend(&experiment_name(out, "evolve"))?;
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
        out.display()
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
    pool.write_listening(out)?;
    let page = dashboard.start(out, &pool)?;
    let outcome = runs::evolve::evolve(&config, out, &pool, &bars, &stop, spec.resume);
    pool.shutdown();
    bars.finish();
    drop(page);
    let outcome = outcome?;
    // The figures are drawn from what the evolution wrote, as `coordinator report` draws them.
    if runs::evolve::read(out)?.1.is_some() {
        let figures = report::evolution::write(out).context("the evolution's figures")?;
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
            out.join("best").display()
        ),
        None => println!(
            "{} generations, {} evaluations; no body has a fitness yet",
            outcome.generations, outcome.evaluations
        ),
    }
    Ok(if outcome.interrupted { ExitCode::from(130) } else { ExitCode::SUCCESS })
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

    fn generation(&self, row: &EvolutionRow) {
        self.generations.set_position(row.generation as u64 + 1);
        self.generations.set_message(format!(
            "best {:.4} (b{:05})  mean {:.4}  population {}  newborns without fitness {}  evaluations {}",
            row.best_fitness.unwrap_or(f64::NAN),
            row.best_body.unwrap_or(0),
            row.mean_fitness.unwrap_or(f64::NAN),
            row.population,
            row.newborns_without_fitness,
            row.evaluations
        ));
    }
}
