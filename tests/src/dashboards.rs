//! What the dashboard's tests share: a synthetic suite folder, a dashboard started on it, and
//! its address once it listens.

use crate::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// The dashboard URL a coordinator printed in its log.
pub fn dashboard_url(p: &Proc) -> String {
    let mut url = String::new();
    wait_for("the dashboard's URL", Duration::from_secs(60), || {
        let log = p.log_text();
        match log.split("dashboard on ").nth(1).and_then(|rest| rest.split_whitespace().next()) {
            Some(u) => {
                url = u.to_string();
                true
            }
            None => false,
        }
    });
    url
}

/// A suite folder of 225 runs (9 robots × 5 targets × 5 seeds), each with a config.toml and a
/// few generations, made without simulating.
pub fn synthetic_suite(dir: &Path) -> PathBuf {
    let out = dir.join("suite225");
    let robots = [
        "spider9", "spider13", "spider17", "gecko7", "gecko12", "gecko17", "babyA", "babyB",
        "babyC",
    ];
    let mut n = 0;
    for robot in robots {
        for target in [-40, -20, 0, 20, 40] {
            for seed in 1..=5 {
                let run = out.join(format!("{robot}_t{target}_s{seed}"));
                std::fs::create_dir_all(&run).unwrap();
                let text = run_config(robot, target, seed);
                std::fs::write(run.join("config.toml"), text).unwrap();
                // The layout `coordinator run` writes today (runs::rows::GenerationRow).
                let mut csv = String::from(
                    "generation,best_fitness,mean_fitness,median_fitness,best_delta_deg,mean_delta_deg,best_dist_projection_m,best_length_tra_m,mover_share,mean_delta_deg_movers,mean_child_minus_parent,mean_oscillating_hinges,species,evaluations,wall_seconds,simulations,learner_seconds\n",
                );
                for g in 0..(n % 7 + 1) {
                    let (best, mean) = (0.1 * g as f64, 0.05 * g as f64);
                    let (delta, mean_delta) = (30.0 - g as f64, 60.0 - g as f64);
                    let (evaluations, wall) = (20 * (g + 1), 10 * (g + 1));
                    csv.push_str(&format!(
                        "{g},{best},{mean},{mean},{delta},{mean_delta},0.5,0.6,0.5,{mean_delta},0,4,1,{evaluations},{wall}.000,{evaluations},0.0100\n"
                    ));
                }
                std::fs::write(run.join("generations.csv"), csv).unwrap();
                n += 1;
            }
        }
    }
    out
}

/// A run's config.toml for `robot`, `target`, `seed`: that of a tiny run made once, edited.
pub fn run_config(robot: &str, target: i32, seed: u64) -> String {
    let template = TEMPLATE.get_or_init(|| {
        let dir = scratch("dashboard-template");
        let args: Vec<String> = [
            "run",
            "spider9",
            "--target",
            "20",
            "--seed",
            "1",
            "--generations",
            "1",
            "--population",
            "4",
            "--duration",
            "1",
            "--in-process",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([dir.display().to_string()])
        .collect();
        Proc::start("template", &bin("coordinator"), &args, &dir.join("run.log"))
            .wait_success(Duration::from_secs(120));
        std::fs::read_to_string(dir.join("spider9_t20_s1/config.toml")).unwrap()
    });
    template
        .replace("robot = \"spider9\"", &format!("robot = \"{robot}\""))
        .replace("target_deg = 20.0", &format!("target_deg = {target}.0"))
        .replace("seed = 1\n", &format!("seed = {seed}\n"))
}

pub static TEMPLATE: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// `coordinator dashboard DIR` on a free loopback port, with `token` in the environment.
pub fn dashboard(dir: &Path, folder: &Path, token: Option<&str>, name: &str) -> (Proc, u16) {
    let port = free_port();
    let args: Vec<String> = vec![
        "dashboard".into(),
        folder.display().to_string(),
        "--bind".into(),
        format!("127.0.0.1:{port}"),
    ];
    let log = dir.join(format!("{name}.log"));
    let file = std::fs::File::create(&log).unwrap();
    let mut command = Command::new(bin("coordinator"));
    command
        .args(&args)
        .env("RUST_LOG", "info")
        .env("TMPDIR", dir.join("tmp"))
        .stdout(file.try_clone().unwrap())
        .stderr(file)
        .stdin(Stdio::null());
    std::fs::create_dir_all(dir.join("tmp")).unwrap();
    match token {
        Some(t) => command.env("DIRLOCO_DASHBOARD_TOKEN", t),
        None => command.env_remove("DIRLOCO_DASHBOARD_TOKEN"),
    };
    let server = Proc { child: command.spawn().unwrap(), log, name: name.to_string() };
    dashboard_url(&server);
    (server, port)
}
