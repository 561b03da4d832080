//! Controllers for `worker simulate`: random CPG parameters from a seed, or a JSON file; and
//! saturated bang-bang ones, like the learner's champions, for the physics tests.

use protocol::layout::Layout;
use protocol::{Body, Coupling, CpgParams, Oscillator};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random CPG parameters for `body`, the same for the same seed on every machine.
///
/// Each oscillator gets opposite-sign weights w_xy ∈ [1, 4] and w_yx ∈ [−4, −1] (so it
/// oscillates at 0.16-0.64 Hz, the range a servo with P = 0.9 can follow), w_xo ∈ [−1, 1],
/// biases ∈ [−0.2, 0.2] and gain ∈ [0.5, 1.5]; each coupling, in both directions, ∈ [−0.5, 0.5].
pub fn random(body: &Body, layout: &Layout, seed: u64) -> CpgParams {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let oscillators = body
        .hinges()
        .into_iter()
        .map(|h| {
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            Oscillator {
                hinge: body.modules[h].id.clone(),
                w_xy: sign * rng.random_range(1.0..4.0),
                w_yx: -sign * rng.random_range(1.0..4.0),
                w_xo: rng.random_range(-1.0..1.0),
                bias_x: rng.random_range(-0.2..0.2),
                bias_y: rng.random_range(-0.2..0.2),
                bias_o: rng.random_range(-0.2..0.2),
                gain: rng.random_range(0.5..1.5),
            }
        })
        .collect();
    let mut couplings = Vec::new();
    for &(a, b) in &layout.couplings {
        for (from, to) in [(a, b), (b, a)] {
            couplings.push(Coupling {
                from: body.modules[from].id.clone(),
                to: body.modules[to].id.clone(),
                weight: rng.random_range(-0.5..0.5),
            });
        }
    }
    CpgParams { oscillators, couplings }
}

/// A saturated controller like those the learner finds: strong couplings, so that modes grow
/// until the states sit at the CPG's clamp, and gains of order 100, so that every command is a
/// square wave between the hinge's limits, switching several times per second (bang-bang).
pub fn bang_bang(body: &Body, layout: &Layout, seed: u64) -> CpgParams {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let oscillators = body
        .hinges()
        .into_iter()
        .map(|h| {
            let w = rng.random_range(3.0..12.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            Oscillator {
                hinge: body.modules[h].id.clone(),
                w_xy: w,
                w_yx: -w,
                w_xo: rng.random_range(-2.0..2.0),
                bias_x: rng.random_range(-1.0..1.0),
                bias_y: rng.random_range(-1.0..1.0),
                bias_o: rng.random_range(-1.0..1.0),
                gain: rng.random_range(50.0..300.0),
            }
        })
        .collect();
    let mut couplings = Vec::new();
    for &(a, b) in &layout.couplings {
        for (from, to) in [(a, b), (b, a)] {
            couplings.push(Coupling {
                from: body.modules[from].id.clone(),
                to: body.modules[to].id.clone(),
                weight: rng.random_range(-3.0..3.0),
            });
        }
    }
    CpgParams { oscillators, couplings }
}

/// `params` with every weight, bias and gain multiplied by (1 + `relative`·N(0, 1)), drawn
/// from `seed`: a neighbour of a controller, to see how sharp its fitness peak is. Values stay
/// within the range a controller may hold.
pub fn perturbed(params: &CpgParams, relative: f64, seed: u64) -> CpgParams {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut scale = |v: f64| {
        // Box-Muller: one standard normal from two uniforms in (0, 1].
        let (u, w): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random());
        let n = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * w).cos();
        (v * (1.0 + relative * n))
            .clamp(-protocol::controller::MAX_PARAMETER, protocol::controller::MAX_PARAMETER)
    };
    let mut p = params.clone();
    for o in &mut p.oscillators {
        for v in [
            &mut o.w_xy,
            &mut o.w_yx,
            &mut o.w_xo,
            &mut o.bias_x,
            &mut o.bias_y,
            &mut o.bias_o,
            &mut o.gain,
        ] {
            *v = scale(*v);
        }
    }
    for c in &mut p.couplings {
        c.weight = scale(c.weight);
    }
    p
}

/// Why a controller file was refused; each kind names the file (`source`).
#[derive(Debug, thiserror::Error)]
pub enum ControllerFileError {
    #[error("reading controller file {path}")]
    Read { path: String, source: std::io::Error },
    #[error("{file}: not a valid controller file")]
    Parse { file: String, source: serde_json::Error },
    #[error("{file}: the controller does not fit robot `{robot}`")]
    Misfit { file: String, robot: String, source: protocol::controller::ControllerError },
}

/// Reads a controller file (the JSON form documented in `protocol::controller`) and checks it
/// fits the body.
pub fn load(
    path: &std::path::Path,
    body: &Body,
    layout: &Layout,
) -> Result<CpgParams, ControllerFileError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ControllerFileError::Read { path: path.display().to_string(), source })?;
    parse(&text, &path.display().to_string(), body, layout)
}

/// Reads a controller file's text; errors name `file`.
pub fn parse(
    text: &str,
    file: &str,
    body: &Body,
    layout: &Layout,
) -> Result<CpgParams, ControllerFileError> {
    let params: CpgParams = serde_json::from_str(text)
        .map_err(|source| ControllerFileError::Parse { file: file.to_string(), source })?;
    params.validate(body, layout).map_err(|source| ControllerFileError::Misfit {
        file: file.to_string(),
        robot: body.name.clone(),
        source,
    })?;
    Ok(params)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_controllers_are_valid_and_reproducible() {
        for name in protocol::robot_file::builtin_names() {
            let body = protocol::robot_file::builtin(name).unwrap();
            let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
            let a = random(&body, &layout, 7);
            a.validate(&body, &layout).unwrap();
            assert_eq!(a, random(&body, &layout, 7));
            assert_ne!(a, random(&body, &layout, 8));
            assert_eq!(a.couplings.len(), 2 * layout.couplings.len());
        }
    }
}
