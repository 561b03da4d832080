//! What the evolution tests share: `coordinator evolve` started on a folder, its files read
//! back, and two evolutions compared file by file.

use crate::*;
use std::path::Path;

/// The arguments of the tests' evolution of `body_generations` generations (4 bodies, 3
/// newborns each, 10 evaluations of 4 s, seed 3) in `out`.
pub fn evolution_args(out: &Path, body_generations: u32) -> Vec<String> {
    let mut args: Vec<String> = [
        "evolve",
        "--target",
        "20",
        "--bodies",
        "4",
        "--offspring",
        "3",
        "--infancy-evaluations",
        "10",
        "--duration",
        "4",
        "--seed",
        "3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(["--body-generations".into(), body_generations.to_string()]);
    args.extend(["--out".into(), out.display().to_string()]);
    args
}

/// The tests' evolution of 4 generations in `dir/out`, on `workers` local workers.
pub fn evolve(dir: &Path, out: &str, workers: &str, extra: &[&str]) -> Proc {
    let mut args = evolution_args(&dir.join(out), 4);
    args.extend(["--local-workers".into(), workers.into()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    Proc::start(out, &bin("coordinator"), &args, &dir.join(format!("{out}-{}.log", extra.len())))
}

pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// Two evolution folders hold the same evolution: the same config, bodies, generations (but
/// wall time), best body, and every infancy the same run; `infancies` infancy folders.
pub fn assert_same_evolution(a: &Path, b: &Path, infancies: usize) {
    for file in ["evolve.toml", "bodies.csv", "best/body.json"] {
        assert_eq!(
            read(&a.join(file)),
            read(&b.join(file)),
            "{file} of {} and {}",
            a.display(),
            b.display()
        );
    }
    assert_eq!(
        without_columns(&read(&a.join("generations.csv")), &["wall_seconds"]),
        without_columns(&read(&b.join("generations.csv")), &["wall_seconds"])
    );
    let runs = |d: &Path| {
        let mut names: Vec<String> = std::fs::read_dir(d.join("infancy"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let names = runs(a);
    assert_eq!(names.len(), infancies, "{names:?}");
    assert_eq!(names, runs(b));
    for name in names {
        assert_same_run(&a.join("infancy").join(&name), &b.join("infancy").join(&name));
    }
}

/// Each newborn's infancy (every body after generation 0) on target 20 in evolution `out`:
/// its folder, its `config.toml`, and its evaluations' origins in order.
pub fn newborn_infancies(out: &Path) -> Vec<(std::path::PathBuf, String, Vec<String>)> {
    let bodies = read(&out.join("bodies.csv"));
    let newborns: Vec<u32> = bodies
        .lines()
        .skip(1)
        .filter(|l| !l.split(',').nth(2).unwrap().starts_with('0'))
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(!newborns.is_empty(), "{bodies}");
    newborns
        .into_iter()
        .map(|id| {
            let run = out.join(format!("infancy/b{id:05}_t20"));
            let origins = read(&run.join("evaluations.csv"))
                .lines()
                .skip(1)
                .map(|l| l.split(',').nth(2).unwrap().to_string())
                .collect();
            (run.clone(), read(&run.join("config.toml")), origins)
        })
        .collect()
}

/// The infancy runs an evolution's generations.csv says it learned, summed.
pub fn infancy_runs(out: &Path) -> usize {
    let text = read(&out.join("generations.csv"));
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "infancies").expect("an infancies column");
    text.lines().skip(1).map(|l| l.split(',').nth(column).unwrap().parse::<usize>().unwrap()).sum()
}

pub fn column(header: &str, name: &str) -> usize {
    header
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {header}"))
}
