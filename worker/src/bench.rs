//! Measurements behind BENCHMARKS.md: the cost of an evaluation (`worker bench`) and the
//! convergence of its outcome in the physics step (`worker converge`).

use protocol::layout::Layout;
use protocol::{Body, EvaluationRequest, EvaluationResult, SimProfile};
use sim::controller;
use sim::evaluate::{
    Diagnostics, EvaluationError, evaluate, evaluate_fixed_targets, evaluate_with_diagnostics,
};
use std::time::Instant;

/// The MuJoCo baseline (`bench/mujoco/`): where its script is and which Python runs it.
#[derive(Clone, Debug)]
pub struct Mujoco {
    pub python: std::path::PathBuf,
    pub dir: std::path::PathBuf,
}

impl Mujoco {
    /// Checks that the script is there and that the Python can import mujoco; the error says
    /// what to do.
    pub fn check(&self) -> Result<(), String> {
        let script = self.dir.join("mujoco_time.py");
        if !script.is_file() {
            return Err(format!(
                "{} is not there: give --mujoco-dir, the folder of mujoco_time.py and mjcf/ (bench/mujoco in the repository)",
                script.display()
            ));
        }
        let out = std::process::Command::new(&self.python)
            .args(["-c", "import mujoco, numpy; print(mujoco.__version__)"])
            .output();
        match out {
            Ok(o) if o.status.success() => Ok(()),
            Ok(o) => Err(format!(
                "{} cannot import mujoco and numpy ({}): python3 -m venv .venv && .venv/bin/pip install mujoco==4.0.1 numpy, then --mujoco-python .venv/bin/python",
                self.python.display(),
                String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or("").trim()
            )),
            Err(e) => Err(format!("cannot run {}: {e}", self.python.display())),
        }
    }

    /// MuJoCo's median wall seconds (of `reps`) for 60 s of `robot`.
    pub fn seconds(&self, robot: &str, reps: usize) -> Result<f64, String> {
        let script = self.dir.join("mujoco_time.py");
        let o = std::process::Command::new(&self.python)
            .arg(&script)
            .args([robot, "--reps", &reps.to_string()])
            .output()
            .map_err(|e| format!("cannot run {}: {e}", self.python.display()))?;
        let text = String::from_utf8_lossy(&o.stdout);
        if !o.status.success() {
            return Err(format!(
                "{} {robot} failed: {}",
                script.display(),
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        text.trim().parse().map_err(|_| {
            format!("{} {robot} printed {:?}, not seconds", script.display(), text.trim())
        })
    }
}

/// The geometric mean of `v` (NaN when empty).
pub fn geometric_mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    (v.iter().map(|x| x.ln()).sum::<f64>() / v.len() as f64).exp()
}

/// One robot's cost figures.
#[derive(Clone, Debug)]
pub struct BenchRow {
    pub robot: String,
    pub hinges: usize,
    pub evaluations: usize,
    /// Median wall seconds per evaluation.
    pub wall_median: f64,
    /// Median CPU seconds per evaluation (NaN where the platform does not say).
    pub cpu_median: f64,
    /// Simulated seconds (settling included) per CPU second of the median evaluation.
    pub real_time_factor: f64,
    pub invalid: usize,
    pub worst: Diagnostics,
    /// How far the core moves in the evaluation time with every servo holding 0 (m).
    pub hold_drift: f64,
}

pub use protocol::stats::median;

/// A request for `body` under the random controller of `seed`, walking straight ahead.
pub fn random_request(
    body: &Body,
    profile: &SimProfile,
    seed: u64,
) -> Result<EvaluationRequest, EvaluationError> {
    let layout = Layout::for_profile(body, profile)?;
    Ok(EvaluationRequest {
        body: body.clone(),
        controller: controller::random(body, &layout, seed),
        target_deg: 0.0,
        profile: profile.clone(),
    })
}

/// Times `evaluations` evaluations of random controllers (seeds 1..) of `body` on this thread.
pub fn bench(
    body: &Body,
    profile: &SimProfile,
    evaluations: usize,
) -> Result<BenchRow, EvaluationError> {
    let mut walls = Vec::new();
    let mut cpus = Vec::new();
    let mut invalid = 0;
    let mut worst = Diagnostics { min_up_z: 1.0, ..Default::default() };
    for seed in 1..=evaluations as u64 {
        let request = random_request(body, profile, seed)?;
        let (t0, c0) = (Instant::now(), sim::cpu::thread_seconds());
        let e = evaluate_with_diagnostics(&request, false)?;
        walls.push(t0.elapsed().as_secs_f64());
        cpus.push(match (c0, sim::cpu::thread_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => f64::NAN,
        });
        invalid += usize::from(e.result.fitness.is_none());
        let d = e.diagnostics;
        worst.max_joint_gap = worst.max_joint_gap.max(d.max_joint_gap);
        worst.max_hinge_angle = worst.max_hinge_angle.max(d.max_hinge_angle);
        worst.min_up_z = worst.min_up_z.min(d.min_up_z);
        worst.max_speed = worst.max_speed.max(d.max_speed);
    }
    let cpu_median = median(cpus);
    let wall_median = median(walls);
    let simulated = profile.timing.duration_seconds
        + profile.settle_steps() as f64 / profile.physics.step_hz as f64;
    let per = if cpu_median.is_finite() { cpu_median } else { wall_median };
    Ok(BenchRow {
        hold_drift: hold_drift(body, profile)?,
        robot: body.name.clone(),
        hinges: body.hinges().len(),
        evaluations,
        wall_median,
        cpu_median,
        real_time_factor: simulated / per,
        invalid,
        worst,
    })
}

/// How far (m, in 3-D) the core moves from T0 to T1 with every servo holding 0; infinite if
/// the evaluation is invalid.
pub fn hold_drift(body: &Body, profile: &SimProfile) -> Result<f64, EvaluationError> {
    let request = random_request(body, profile, 0)?;
    let zeros = vec![0.0; body.hinges().len()];
    let e = evaluate_fixed_targets(&request, &zeros)?;
    Ok(match (e.result.fitness, e.result.trajectory.first(), e.result.trajectory.last()) {
        (Some(_), Some(a), Some(b)) => {
            ((b.x - a.x).powi(2) + (b.y - a.y).powi(2) + (b.z - a.z).powi(2)).sqrt()
        }
        _ => f64::INFINITY,
    })
}

/// The planar displacement from T0 to T1 of a result's trajectory (m).
pub fn displacement(result: &EvaluationResult) -> Option<[f64; 2]> {
    let (a, b) = (result.trajectory.first()?, result.trajectory.last()?);
    Some([b.x - a.x, b.y - a.y])
}

/// One robot's convergence figures: the same random controllers at the profile's step and at
/// half of it.
#[derive(Clone, Debug)]
pub struct ConvergeRow {
    pub robot: String,
    pub controllers: usize,
    /// Median |d_h − d_{h/2}| / |d_{h/2}| of the 60 s distance travelled.
    pub median_distance_error: f64,
    /// The same for the displacement vector (direction included).
    pub median_vector_error: f64,
    /// Median distance at half the step (m): how far these controllers move.
    pub median_distance: f64,
    /// Evaluations invalid at either step.
    pub invalid: usize,
}

/// Relative differences below this distance (m) are measured against it instead, so that
/// controllers that barely move do not dominate the median with noise over nothing.
pub const DISTANCE_FLOOR: f64 = 0.02;

/// Compares `controllers` random controllers of `body` at the profile's step and at half it.
pub fn converge(
    body: &Body,
    profile: &SimProfile,
    controllers: usize,
) -> Result<ConvergeRow, EvaluationError> {
    let mut fine = profile.clone();
    fine.physics.step_hz *= 2;
    let mut distance_errors = Vec::new();
    let mut vector_errors = Vec::new();
    let mut distances = Vec::new();
    let mut invalid = 0;
    for seed in 1..=controllers as u64 {
        let coarse_result = evaluate(&random_request(body, profile, seed)?)?;
        let fine_result = evaluate(&random_request(body, &fine, seed)?)?;
        match (
            coarse_result.fitness.and(displacement(&coarse_result)),
            fine_result.fitness.and(displacement(&fine_result)),
        ) {
            (Some(c), Some(f)) => {
                let (dc, df) = (c[0].hypot(c[1]), f[0].hypot(f[1]));
                let scale = df.max(DISTANCE_FLOOR);
                distance_errors.push((dc - df).abs() / scale);
                vector_errors.push((c[0] - f[0]).hypot(c[1] - f[1]) / scale);
                distances.push(df);
            }
            _ => invalid += 1,
        }
    }
    Ok(ConvergeRow {
        robot: body.name.clone(),
        controllers,
        median_distance_error: median(distance_errors),
        median_vector_error: median(vector_errors),
        median_distance: median(distances),
        invalid,
    })
}

/// A learned controller from a run folder: its body, target and profile as the run had them.
pub struct LearnedGait {
    pub name: String,
    pub body: Body,
    pub request: EvaluationRequest,
}

/// Reads `RUN/body.json`, `RUN/config.toml` (its target and `[profile]`) and
/// `RUN/best/controller.json`.
pub fn learned_gait(run: &std::path::Path) -> anyhow::Result<LearnedGait> {
    use anyhow::Context;
    let read = |file: &str| {
        std::fs::read_to_string(run.join(file))
            .with_context(|| format!("reading {}", run.join(file).display()))
    };
    let body = protocol::robot_file::parse(
        &read("body.json")?,
        &run.join("body.json").display().to_string(),
    )?;
    let config: toml::Table = toml::from_str(&read("config.toml")?)
        .with_context(|| format!("{}: not TOML", run.join("config.toml").display()))?;
    let target_deg = config
        .get("target_deg")
        .and_then(|t| t.as_float())
        .with_context(|| format!("{}: no target_deg", run.join("config.toml").display()))?;
    let profile: SimProfile = config
        .get("profile")
        .cloned()
        .with_context(|| format!("{}: no [profile]", run.join("config.toml").display()))?
        .try_into()
        .with_context(|| {
            format!(
                "{}: its [profile] is not one this worker reads",
                run.join("config.toml").display()
            )
        })?;
    let layout = Layout::for_profile(&body, &profile)?;
    let controller = controller::load(&run.join("best/controller.json"), &body, &layout)?;
    let name = run
        .iter()
        .rev()
        .take(2)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .map(|c| c.to_string_lossy())
        .collect::<Vec<_>>()
        .join("/");
    Ok(LearnedGait {
        name,
        request: EvaluationRequest { body: body.clone(), controller, target_deg, profile },
        body,
    })
}

/// A learned gait's fitness (Eq. 5) at a step rate and at a finer one.
#[derive(Clone, Debug)]
pub struct GaitStepRow {
    pub name: String,
    pub coarse: f64,
    pub fine: f64,
}

/// Evaluates `gait` with the physics at `step_hz` and at `step_hz × factor`.
pub fn gait_step(
    gait: &LearnedGait,
    step_hz: u32,
    factor: u32,
) -> Result<GaitStepRow, EvaluationError> {
    let at = |hz: u32| -> Result<f64, EvaluationError> {
        let mut request = gait.request.clone();
        request.profile.physics.step_hz = hz;
        Ok(evaluate(&request)?.score())
    };
    Ok(GaitStepRow { name: gait.name.clone(), coarse: at(step_hz)?, fine: at(step_hz * factor)? })
}

/// Spearman's rank correlation of two equally long samples (ties get their mean rank).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    fn ranks(v: &[f64]) -> Vec<f64> {
        let mut order: Vec<usize> = (0..v.len()).collect();
        order.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
        let mut r = vec![0.0; v.len()];
        let mut k = 0;
        while k < order.len() {
            let mut end = k;
            while end + 1 < order.len() && v[order[end + 1]] == v[order[k]] {
                end += 1;
            }
            for &i in &order[k..=end] {
                r[i] = (k + end) as f64 / 2.0 + 1.0;
            }
            k = end + 1;
        }
        r
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let n = a.len() as f64;
    let mean = (n + 1.0) / 2.0;
    let cov: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - mean) * (y - mean)).sum();
    let var = |r: &[f64]| r.iter().map(|x| (x - mean).powi(2)).sum::<f64>();
    cov / (var(&ra) * var(&rb)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_is_rank_correlation_with_ties_shared() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert!((spearman(&a, &[10.0, 20.0, 30.0, 40.0]) - 1.0).abs() < 1e-12);
        assert!((spearman(&a, &[4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        // Only the order counts, not the values.
        assert!((spearman(&a, &[0.1, 5.0, 6.0, 1e9]) - 1.0).abs() < 1e-12);
        // Ties get their mean rank: ranks (1, 2.5, 2.5, 4) against (1, 2, 3, 4).
        let rho = spearman(&[1.0, 2.0, 2.0, 3.0], &a);
        assert!((rho - 0.948_683_298_050_513_8).abs() < 1e-12, "{rho}");
    }
}
