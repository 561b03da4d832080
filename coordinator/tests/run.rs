//! Learning runs end to end, small enough for CI: the run folder, determinism, replay, the
//! cache, and the learners and fitnesses through the same loop.

mod common;
use common::*;
use protocol::EvaluationRequest;
use runs::evaluator::LocalEvaluator;
use runs::run::{RunConfig, replay, resume, run};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Pins the physics to committed results: each of the nine robots' champions in
/// docs/results/directed_suite (60 s, learned gaits) must replay bit for bit. A change to
/// the simulator or to the patched rapier (vendor/) that moves any result fails here.
#[test]
fn the_committed_champions_of_the_nine_robots_replay_exactly() {
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results/directed_suite");
    for robot in [
        "spider9", "spider13", "spider17", "gecko7", "gecko12", "gecko17", "babyA", "babyB",
        "babyC",
    ] {
        let dir = suite.join(format!("{robot}_t20_s1"));
        let r = replay(&dir).unwrap_or_else(|e| panic!("{}: {e:#}", dir.display()));
        assert!(r.exact(), "{}: {r:?}", dir.display());
    }
}

#[test]
fn a_run_writes_its_folder_and_replays_exactly() {
    let dir = scratch("folder");
    let outcome = run(
        &small(1),
        &body(),
        &dir,
        &mut LocalEvaluator::new(2),
        &mut (),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(!outcome.interrupted);
    assert_eq!(outcome.summaries.len(), 3);
    // The run writes data; the launcher draws its figures from it, as here.
    report::plots::draw_all(&dir, &outcome.summaries, &outcome.champions, &small(1)).unwrap();
    for f in [
        "config.toml",
        "body.json",
        "generations.csv",
        "evaluations.csv",
        "best/genome.json",
        "best/controller.json",
        "best/trajectory.csv",
        "best/result.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(
        config.contains("couplings = \"common-module\""),
        "the coupling rule is stored: {config}"
    );
    // δ in radians (the fitness's unit) and in degrees (the CSVs' and figures').
    let result: serde_json::Value = serde_json::from_str(&read(&dir, "best/result.json")).unwrap();
    let (rad, deg) = (result["delta"].as_f64().unwrap(), result["delta_deg"].as_f64().unwrap());
    assert_eq!(deg, rad.to_degrees(), "{result}");
    for f in ["fitness", "delta", "trajectories"] {
        for ext in ["png", "svg"] {
            let p = dir.join(format!("{f}.{ext}"));
            assert!(std::fs::metadata(&p).unwrap().len() > 1000, "{} is empty", p.display());
        }
    }
    let generations = std::fs::read_to_string(dir.join("generations.csv")).unwrap();
    assert_eq!(
        generations.lines().next().unwrap(),
        "generation,best_fitness,mean_fitness,median_fitness,best_delta_deg,mean_delta_deg,best_dist_projection_m,best_length_tra_m,mover_share,mean_delta_deg_movers,mean_child_minus_parent,mean_oscillating_hinges,species,evaluations,wall_seconds,simulations,learner_seconds"
    );
    assert_eq!(generations.lines().count(), 4);
    let evaluations = std::fs::read_to_string(dir.join("evaluations.csv")).unwrap();
    assert_eq!(
        evaluations.lines().next().unwrap(),
        "generation,individual,origin,parent1,parent2,fitness,delta_deg,dist_projection_m,penalty,length_tra_m,displacement_m,oscillating_hinges,valid,reason,mutation"
    );
    assert_eq!(evaluations.lines().count(), 1 + 3 * 8);
    check_descent_and_facts(&evaluations, &generations, 8, small(1).experiment.evolution.elitism);
    // The best controller is the JSON `worker simulate --controller` reads, for this body.
    let params: protocol::CpgParams =
        serde_json::from_str(&std::fs::read_to_string(dir.join("best/controller.json")).unwrap())
            .unwrap();
    params
        .validate(
            &body(),
            &protocol::Layout::new(&body(), &Default::default(), Default::default()).unwrap(),
        )
        .unwrap();
    // Elitism: the best fitness never falls.
    assert!(outcome.summaries.windows(2).all(|w| w[1].best_fitness >= w[0].best_fitness));
    let r = replay(&dir).unwrap();
    assert!(r.exact(), "{r:?}");

    // compare: the window's means are those of the CSV's rows; the champion is analysed.
    let w = report::compare::window(&dir, 1, None).unwrap();
    assert_eq!((w.from, w.to), (1, 2));
    let s = &outcome.summaries;
    assert_eq!(w.mean_delta_deg, (s[1].mean_delta_deg + s[2].mean_delta_deg) / 2.0);
    assert_eq!(w.first_mean_delta_deg, (s[0].mean_delta_deg + s[1].mean_delta_deg) / 2.0);
    assert_eq!(w.mover_share, Some((s[1].mover_share + s[2].mover_share) / 2.0));
    assert_eq!(w.best_fitness, s[2].best_fitness);
    assert_eq!(w.champion_oscillating.1, body().hinges().len());
    let d = w.descent.clone().expect("evaluations.csv is there");
    let elitism = small(1).experiment.evolution.elitism;
    assert_eq!(d.children, 2 * (8 - elitism), "generations 1 and 2, 8 individuals but the elites");
    assert!((0.0..=1.0).contains(&d.of_movers));
    let table = report::compare::markdown(&[w], 1);
    assert!(
        table
            .lines()
            .nth(2)
            .unwrap()
            .starts_with(&format!("| {} | 1-2 |", dir.file_name().unwrap().to_string_lossy())),
        "{table}"
    );
    let line = report::compare::delta_line(&dir, "run".into()).unwrap();
    assert_eq!(line.points, s.iter().map(|g| (g.generation, g.mean_delta_deg)).collect::<Vec<_>>());
    assert_eq!(line.movers, s.iter().map(|g| (g.generation, g.mover_share)).collect::<Vec<_>>());
    let err = report::compare::window(&dir, 2, Some(7)).unwrap_err().to_string();
    assert!(err.contains("not that far yet"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// The descent and the per-evaluation facts of a run's CSVs agree with each other and with
/// the fitness components: generation 0 is all `initial`; every later generation starts with
/// its elites, the previous generation's fittest in order; every child names parents that exist; the
/// displacement is the length of the vector whose projection and penalty the fitness has; the
/// share of movers is that of displacements ≥ 0.1 m.
fn check_descent_and_facts(
    evaluations: &str,
    generations: &str,
    population: usize,
    elitism: usize,
) {
    let rows: Vec<Vec<&str>> =
        evaluations.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let number = |s: &str| s.parse::<f64>().unwrap();
    for (k, r) in rows.iter().enumerate() {
        let (generation, individual) = (k / population, k % population);
        assert_eq!((number(r[0]) as usize, number(r[1]) as usize), (generation, individual));
        if generation == 0 {
            assert_eq!(&r[2..5], ["initial", "", ""], "{r:?}");
        } else if individual < elitism {
            // Elite k is the previous generation's k-th best (the earlier of equals first).
            let previous = &rows[(generation - 1) * population..generation * population];
            let mut order: Vec<usize> = (0..population).collect();
            order.sort_by(|&a, &b| {
                number(previous[b][5]).total_cmp(&number(previous[a][5])).then(a.cmp(&b))
            });
            let best = order[individual];
            assert_eq!(&r[2..5], ["elite", &best.to_string(), ""], "{r:?}");
            assert_eq!(r[5], previous[best][5], "an elite keeps its fitness");
        } else {
            assert!(["clone", "mutant", "crossover", "crossover_mutant"].contains(&r[2]), "{r:?}");
            assert!(number(r[3]) < population as f64);
            assert_eq!(r[4].is_empty(), !r[2].starts_with("crossover"), "{r:?}");
        }
        // What the mutation changed: named for mutants only, from the known parts, in order.
        let mutation = r.last().unwrap();
        assert_eq!(!mutation.is_empty(), r[2].ends_with("mutant"), "{r:?}");
        if !mutation.is_empty() && *mutation != "none" {
            let parts: Vec<&str> = mutation.split('+').collect();
            let known = ["weights", "redraw", "connection", "node", "activation"];
            let at: Vec<usize> = parts
                .iter()
                .map(|p| known.iter().position(|k| k == p).unwrap_or_else(|| panic!("{r:?}")))
                .collect();
            assert!(at.windows(2).all(|w| w[0] < w[1]), "{r:?}");
        }
        assert_eq!(r[12], "true", "{r:?}");
        let (projection, penalty, displacement) = (number(r[7]), number(r[8]), number(r[10]));
        let expected = projection.hypot(penalty / 0.01);
        assert!(
            (displacement - expected).abs() < 1e-9 * expected.max(1.0),
            "{r:?}: |d| {expected}"
        );
        assert!(number(r[11]) <= body().hinges().len() as f64, "{r:?}");
    }
    for (g, line) in generations.lines().skip(1).enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let movers = rows[g * population..(g + 1) * population]
            .iter()
            .filter(|r| number(r[10]) >= 0.1)
            .count();
        assert_eq!(
            number(f[8]),
            movers as f64 / population as f64,
            "mover share of generation {g}"
        );
    }
}

/// The cluster's own path (Zenoh, four local worker slots) with a simulator that holds back
/// about half of the evaluations, chosen by their controller, so that results arrive in an
/// order other than the batch's. Returns the evaluator and the cluster it needs alive.
fn out_of_order(dispatch_log: &Path) -> (cluster::Cluster, cluster::ClusterEvaluator) {
    // A held-back evaluation waits until one that is not held back has finished after it
    // began, so it arrives after a job sent later; released by that signal, not by a sleep.
    // The bound only keeps four held-back jobs in the four slots from waiting for ever.
    let finished = std::sync::Arc::new((std::sync::Mutex::new(0u64), std::sync::Condvar::new()));
    let simulator: sim::Simulator = std::sync::Arc::new(move |request: &EvaluationRequest| {
        let held = request.controller.oscillators[0].w_xy.to_bits().count_ones().is_multiple_of(2);
        let (count, signal) = &*finished;
        if held {
            let guard = count.lock().unwrap();
            let seen = *guard;
            let _ = signal
                .wait_timeout_while(guard, std::time::Duration::from_secs(2), |n| *n == seen)
                .unwrap();
        }
        let result = sim::simulate(request);
        if !held {
            *count.lock().unwrap() += 1;
            signal.notify_all();
        }
        result
    });
    let options = cluster::ClusterOptions {
        cluster: format!("run-order-{}", std::process::id()),
        local_workers: 4,
        ..Default::default()
    };
    let cluster =
        cluster::Cluster::start_with(options, simulator, sim::fingerprint::of_build()).unwrap();
    let evaluator = cluster.evaluator("order", Some(dispatch_log), false).unwrap();
    (cluster, evaluator)
}

#[test]
fn the_same_seed_gives_the_same_run_whatever_the_threads_and_the_arrival_order() {
    let (a, b, c, d) = (scratch("det-a"), scratch("det-b"), scratch("det-c"), scratch("det-d"));
    run(&small(4), &body(), &a, &mut LocalEvaluator::new(1), &mut (), &AtomicBool::new(false))
        .unwrap();
    run(&small(4), &body(), &b, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
        .unwrap();
    let dispatch_log = scratch("det-c-dispatch.csv");
    let (cluster, mut evaluator) = out_of_order(&dispatch_log);
    run(&small(4), &body(), &c, &mut evaluator, &mut (), &AtomicBool::new(false)).unwrap();
    drop(evaluator);
    cluster.shutdown();
    // The accepted results, in the order they arrived: not the batch's in some generation.
    let arrived: Vec<(u32, u32)> = std::fs::read_to_string(&dispatch_log)
        .unwrap()
        .lines()
        .filter(|l| l.contains("accepted"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect();
    let log = std::fs::read_to_string(&dispatch_log).unwrap();
    let cached = log.lines().filter(|l| l.contains("\"cached\"")).count();
    assert!(
        cached >= 2 * 2,
        "the elites of generations 1 and 2 are served from the run's results: {log}"
    );
    assert_eq!(arrived.len() + cached, 3 * 8, "every evaluation arrived or was served once");
    assert!(arrived.windows(2).any(|w| w[1] < w[0]), "results arrived out of order: {arrived:?}");
    run(&small(5), &body(), &d, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
        .unwrap();
    assert_eq!(generations_without_time(&a), generations_without_time(&b));
    assert_eq!(generations_without_time(&a), generations_without_time(&c));
    assert_eq!(read(&a, "evaluations.csv"), read(&b, "evaluations.csv"));
    assert_eq!(read(&a, "evaluations.csv"), read(&c, "evaluations.csv"));
    assert_eq!(read(&a, "best/genome.json"), read(&c, "best/genome.json"));
    assert_ne!(
        read(&a, "evaluations.csv"),
        read(&d, "evaluations.csv"),
        "another seed, another run"
    );
    for dir in [a, b, c, d] {
        std::fs::remove_dir_all(dir).unwrap();
    }
    std::fs::remove_file(dispatch_log).unwrap();
}

/// The cache serves elites, clones and repeated requests from the run's own results: the run
/// is the same in every column but the simulations, with fewer of them.
#[test]
fn the_cache_changes_nothing_but_the_simulations() {
    let mut on = small(8);
    on.experiment.evolution.generations = 4;
    let mut off = on.clone();
    off.evaluation.cache = false;
    let (a, b) = (scratch("cache-on"), scratch("cache-off"));
    let with = run(&on, &body(), &a, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
        .unwrap();
    let without =
        run(&off, &body(), &b, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
            .unwrap();
    for file in [
        "evaluations.csv",
        "best/genome.json",
        "best/controller.json",
        "best/trajectory.csv",
        "best/result.json",
    ] {
        assert_eq!(read(&a, file), read(&b, file), "{file}");
    }
    assert_eq!(
        generations_without(&a, &["wall_seconds", "simulations", "learner_seconds"]),
        generations_without(&b, &["wall_seconds", "simulations", "learner_seconds"])
    );
    let (w, wo) = (with.summaries.last().unwrap(), without.summaries.last().unwrap());
    assert_eq!(
        (wo.evaluations, wo.simulations),
        (32, 32),
        "without the cache every evaluation is simulated"
    );
    // At least the two elites of each generation after the first are known.
    assert!(w.evaluations == 32 && w.simulations <= 32 - 2 * 3, "{} simulations", w.simulations);
    assert_eq!(with.champions, without.champions, "champions keep their trajectories");
    let csv = read(&a, "generations.csv");
    let column = csv.lines().next().unwrap().split(',').position(|c| c == "simulations").unwrap();
    let last = csv.lines().last().unwrap().split(',').nth(column).unwrap().to_string();
    assert_eq!(last, w.simulations.to_string(), "generations.csv counts the simulations");
    for dir in [a, b] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn random_search_runs_through_the_same_loop_resumes_exactly_and_stays_in_its_box() {
    let mut config = small(7);
    config.experiment.learner = runs::config::LearnerName::Random;
    config.experiment.evolution.generations = 4;
    let whole = scratch("random-whole");
    let outcome = run(
        &config,
        &body(),
        &whole,
        &mut LocalEvaluator::new(1),
        &mut (),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(outcome.summaries.len(), 4);
    assert!(read(&whole, "config.toml").contains("learner = \"random\""));
    // Cut after 2 batches, resumed on more threads: the same run.
    let cut = scratch("random-cut");
    let stop = AtomicBool::new(false);
    run(&config, &body(), &cut, &mut LocalEvaluator::new(2), &mut StopAfter(&stop, 2), &stop)
        .unwrap();
    resume(&config, &body(), &cut, &mut LocalEvaluator::new(3), &mut (), &AtomicBool::new(false))
        .unwrap();
    for file in [
        "evaluations.csv",
        "best/genome.json",
        "best/controller.json",
        "best/trajectory.csv",
        "best/result.json",
    ] {
        assert_eq!(read(&whole, file), read(&cut, file), "{file}");
    }
    assert_eq!(generations_without_time(&whole), generations_without_time(&cut));
    // Every candidate is a draw: no parents, no mutation, no species.
    let evaluations = read(&whole, "evaluations.csv");
    assert_eq!(evaluations.lines().count(), 1 + 4 * 8);
    for row in evaluations.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!((f[2], f[3], f[4], *f.last().unwrap()), ("sampled", "", "", ""), "{row}");
    }
    assert!(
        generations_without_time(&whole).lines().skip(1).all(|l| l.split(',').nth(12) == Some("0"))
    );
    // best/: the point in the direct encoding, and a controller inside the box.
    let genotype: serde_json::Value =
        serde_json::from_str(&read(&whole, "best/genome.json")).unwrap();
    assert_eq!(genotype["encoding"], "direct");
    let params: protocol::CpgParams =
        serde_json::from_str(&read(&whole, "best/controller.json")).unwrap();
    let limits = &config.experiment.direct;
    for o in &params.oscillators {
        assert!(
            o.w_xy.abs() <= limits.oscillator_weight_limit
                && o.w_yx == -o.w_xy
                && o.w_xo.abs() <= limits.output_weight_limit,
            "{o:?}"
        );
        assert!(
            [o.bias_x, o.bias_y, o.bias_o].iter().all(|b| b.abs() <= limits.bias_limit)
                && o.gain == 1.0,
            "{o:?}"
        );
    }
    assert!(params.couplings.iter().all(|c| c.weight.abs() <= limits.coupling_limit));
    assert!(replay(&whole).unwrap().exact());
    // A checkpoint of one learner does not resume as another.
    let mut other = config.clone();
    other.experiment.learner = runs::config::LearnerName::Hyperneat;
    let err = resume(
        &other,
        &body(),
        &cut,
        &mut LocalEvaluator::new(1),
        &mut (),
        &AtomicBool::new(false),
    )
    .unwrap_err();
    assert!(
        format!("{err:#}").contains("experiment.learner: stored \"random\", now \"hyperneat\""),
        "{err:#}"
    );
    for dir in [whole, cut] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// The fitness seam: a run named `fitness = "projection"` optimises the distance along the
/// target only. Its fitness column is each evaluation's distProjection, its champion is the
/// evaluation that went farthest, the replay agrees, and the paper's fitness stays out of
/// config.toml at its default. NSGA-II reads its objectives through the same seam.
#[test]
fn a_second_fitness_is_optimised_through_the_seam() {
    let out = scratch("projection");
    let mut config = small(4);
    config.experiment.learner = runs::config::LearnerName::Random;
    config.experiment.fitness = learn::fitness::FitnessName::Projection;
    run(&config, &body(), &out, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
        .unwrap();
    assert!(read(&out, "config.toml").contains("fitness = \"projection\""));
    let stored: RunConfig = toml::from_str(&read(&out, "config.toml")).unwrap();
    assert_eq!(stored.experiment.fitness, learn::fitness::FitnessName::Projection);
    let csv = read(&out, "evaluations.csv");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (fitness, projection) = (column("fitness"), column("dist_projection_m"));
    let mut farthest = f64::NEG_INFINITY;
    for line in csv.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        let (f, d): (f64, f64) =
            (fields[fitness].parse().unwrap(), fields[projection].parse().unwrap());
        assert!(
            (f - d).abs() <= 1e-9 * d.abs().max(1.0),
            "fitness {f} is not distProjection {d}: {line}"
        );
        farthest = farthest.max(f);
    }
    let best: f64 = read(&out, "generations.csv")
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(best, farthest, "the best of the run is the farthest evaluation");
    let r = replay(&out).unwrap();
    assert!(r.exact(), "{r:?}");
    assert_eq!(r.replayed_fitness, farthest);
    // The paper's fitness at its default is not written, so configs stay as they were.
    let paper = scratch("directed");
    run(&small(4), &body(), &paper, &mut LocalEvaluator::new(2), &mut (), &AtomicBool::new(false))
        .unwrap();
    assert!(!read(&paper, "config.toml").contains("fitness ="), "{}", read(&paper, "config.toml"));
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&paper);
}
