//! `chaos`: the chaos soak of the cluster (`harness::chaos`), with its figures printed.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Runs a small suite (spider9 and gecko7 at +20°, 2 s evaluations) again and again for
/// MINUTES on local worker processes that are killed and restarted or paused (SIGSTOP, from
/// 0.5 to 12 s) every 1-3 s, with the coordinator killed twice in every suite and resumed;
/// then compares every suite's CSVs and best/ files with an undisturbed in-process run and
/// prints the kills survived, the jobs re-queued, and the evaluations lost and counted twice
/// (both must be 0). Build the workspace first (cargo build --profile ci --workspace), and
/// run it from target/ci/ (cargo run --profile ci -p dirloco-tests --bin chaos -- ...).
#[derive(Parser)]
struct Cli {
    /// Suites are started for this long; the last runs to its end.
    #[arg(long, default_value_t = 2.0)]
    minutes: f64,
    /// Worker processes, one slot each.
    #[arg(long, default_value_t = 4)]
    workers: usize,
    /// Generations of each run.
    #[arg(long, default_value_t = 15)]
    generations: u32,
    /// Seeds which worker is disturbed, how and when.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where the suites and their logs go (default: a fresh folder under the temp dir).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if !(cli.minutes.is_finite() && cli.minutes > 0.0) {
        eprintln!("chaos: --minutes {}: expected a positive number", cli.minutes);
        return ExitCode::FAILURE;
    }
    let options = harness::chaos::ChaosOptions {
        duration: Duration::from_secs_f64(cli.minutes * 60.0),
        workers: cli.workers,
        seed: cli.seed,
        out: cli.out.unwrap_or_else(|| harness::scratch("chaos")),
        generations: cli.generations,
    };
    eprintln!(
        "chaos: {} worker processes, suites of 2 runs × {} generations, for {} min -> {}",
        options.workers,
        options.generations,
        cli.minutes,
        options.out.display()
    );
    match harness::chaos::soak(&options, &mut |what| eprintln!("chaos: {what}")) {
        Ok(r) => {
            println!(
                "| suites | seconds | worker kills | worker pauses | coordinator kills | jobs re-queued | evaluations lost | counted twice | runs differing |"
            );
            println!("|---|---|---|---|---|---|---|---|---|");
            println!(
                "| {} | {:.0} | {} | {} | {} | {} | {} | {} | {} |",
                r.suites,
                r.seconds,
                r.worker_kills,
                r.worker_pauses,
                r.coordinator_kills,
                r.requeued,
                r.lost,
                r.counted_twice,
                r.differences.len()
            );
            for d in &r.differences {
                println!("  {d}");
            }
            if r.lost == 0 && r.counted_twice == 0 && r.differences.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        Err(e) => {
            eprintln!("chaos: {e:#}");
            ExitCode::FAILURE
        }
    }
}
