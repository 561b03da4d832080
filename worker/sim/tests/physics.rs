//! Physics sanity on all nine robots (run optimised: `cargo test --profile ci`, as CI does).

use protocol::{EvaluationRequest, Layout, SimProfile, robot_file};
use sim::evaluate::{evaluate, evaluate_fixed_targets, evaluate_with_diagnostics};
use sim::{controller, servo};

fn request(name: &str, seed: u64) -> EvaluationRequest {
    let body = robot_file::builtin(name).unwrap();
    let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
    EvaluationRequest {
        controller: controller::random(&body, &layout, seed),
        body,
        target_deg: 0.0,
        profile: SimProfile::default(),
    }
}

#[test]
fn holding_zero_the_core_stays_put_and_upright() {
    for name in robot_file::builtin_names() {
        let req = request(name, 1);
        let zeros = vec![0.0; req.body.hinges().len()];
        let e = evaluate_fixed_targets(&req, &zeros).unwrap();
        let t = &e.result.trajectory;
        let (a, b) = (t.first().unwrap(), t.last().unwrap());
        let moved = ((b.x - a.x).powi(2) + (b.y - a.y).powi(2) + (b.z - a.z).powi(2)).sqrt();
        eprintln!(
            "{name}: moved {:.2e} m, min up {:.4}, z0 {:.5}",
            moved, e.diagnostics.min_up_z, a.z
        );
        assert!(e.result.fitness.is_some(), "{name}: {:?}", e.result.validity);
        assert!(moved < 1e-3, "{name}: the core moved {moved} m holding still");
        assert!(
            e.diagnostics.min_up_z > 0.9,
            "{name}: the core tilted to up_z {}",
            e.diagnostics.min_up_z
        );
    }
}

/// The mass (kg) on the far side of hinge module `h`: its subtree, the servo half included.
fn module_mass(body: &protocol::Body, i: usize) -> f64 {
    let g = protocol::Geometry::default();
    match body.modules[i].kind {
        protocol::ModuleKind::Core => g.core_mass,
        protocol::ModuleKind::FixedBrick => g.brick_mass,
        protocol::ModuleKind::ActiveHinge => g.hinge_frame_mass + g.hinge_servo_mass,
    }
}

/// An upper bound (N·m) on the load of hinge module `h`: the weight of every module on its far
/// side times its horizontal distance from the joint. It bounds both the gravity moment about a
/// horizontal axis and the friction moment about a vertical one (friction coefficient 1).
fn far_side_moment(body: &protocol::Body, layout: &Layout, h: usize) -> f64 {
    let in_subtree = |mut i: usize| loop {
        if i == h {
            return true;
        }
        match body.modules[i].parent {
            Some(p) => i = p,
            None => return false,
        }
    };
    let anchor = layout.modules[h].joint.as_ref().unwrap().anchor;
    (0..body.modules.len())
        .filter(|&i| i != h && in_subtree(i))
        .map(|i| {
            let p = layout.modules[i].position;
            module_mass(body, i) * 9.81 * (p[0] - anchor[0]).hypot(p[1] - anchor[1])
        })
        .sum()
}

/// Each hinge in turn steps to a target while the others hold 0; its angle at every controller
/// update follows the servo law's prediction (the error shrinks by 1 − P·dt per update).
///
/// The prediction holds while neither the torque nor the speed limit binds, so each hinge is
/// stepped where it moves freely: a horizontal hinge in the direction that lifts its far side
/// (the other way pushes a foot into the ground and stalls at the torque limit, as a real servo
/// would), a vertical hinge both ways; and only hinges whose far side's static moment is within the
/// torque limit (a spine hinge dragging half the robot may need more, and stalls).
#[test]
fn a_hinge_stepped_to_a_target_follows_the_servo_law() {
    let mut worst_overall: f64 = 0.0;
    let mut stepped = 0;
    for name in robot_file::builtin_names() {
        let mut req = request(name, 1);
        req.profile.timing.duration_seconds = 4.0;
        let layout = Layout::for_profile(&req.body, &req.profile).unwrap();
        let hinges = req.body.hinges();
        let dt = 1.0 / req.profile.cpg.controller_hz as f64;
        for (i, &h) in hinges.iter().enumerate() {
            let joint = layout.modules[h].joint.as_ref().unwrap();
            let a = joint.axis;
            if far_side_moment(&req.body, &layout, h) > req.profile.servo.max_torque {
                continue;
            }
            let targets_to_try: Vec<f64> = if a[2].abs() > 0.5 {
                vec![0.3, -0.3]
            } else {
                // The far side points along the hinge's local +x (it attaches by slot 0 here).
                let r = layout.modules[h].rotation;
                let d = [r[0][0], r[1][0], r[2][0]];
                let lift = a[0] * d[1] - a[1] * d[0]; // (a × d)·z: > 0 means +θ lifts
                vec![0.3f64.copysign(lift)]
            };
            for target in targets_to_try {
                let mut targets = vec![0.0; hinges.len()];
                targets[i] = target;
                let e = evaluate_fixed_targets(&req, &targets).unwrap();
                assert!(e.result.fitness.is_some(), "{name} hinge {i}: {:?}", e.result.validity);
                let angles = &e.diagnostics.hinge_angles[i];
                let start = angles[0];
                let worst = angles
                    .iter()
                    .enumerate()
                    .map(|(k, a)| {
                        (a - servo::predicted_angle(
                            start,
                            target,
                            k as u32,
                            dt,
                            &req.profile.servo,
                        ))
                        .abs()
                    })
                    .fold(0.0, f64::max);
                assert!(
                    worst < 0.02,
                    "{name} hinge {i} to {target:+}: {worst:.4} rad off the servo law"
                );
                // After 4 s the error has shrunk to (1 − 0.1125)^32 ≈ 2% of the step.
                assert!((angles[angles.len() - 1] - target).abs() < 0.03, "{name} hinge {i}");
                worst_overall = worst_overall.max(worst);
                stepped += 1;
            }
        }
    }
    eprintln!("{stepped} steps, worst deviation from the servo law {worst_overall:.4} rad");
    assert!(stepped > 100);
}

/// Runs `each` on every built-in robot, in two threads: the machine's two cores.
fn on_every_robot(each: impl Fn(&str) + Sync) {
    let names = &robot_file::builtin_names();
    let each = &each;
    std::thread::scope(|s| {
        for first in 0..2 {
            s.spawn(move || names.iter().skip(first).step_by(2).for_each(|name| each(name)));
        }
    });
}

/// Evaluates `req`, checking what every evaluation must be: valid, with finite fitness, no
/// explosion (the core below 2 m/s and 0.15 m), and the whole 60 s simulated.
fn evaluate_sanely(name: &str, seed: u64, req: &EvaluationRequest) -> sim::evaluate::Evaluation {
    let e = evaluate_with_diagnostics(req, false).unwrap();
    let f =
        e.result.fitness.unwrap_or_else(|| panic!("{name} seed {seed}: {:?}", e.result.validity));
    for v in [f.fitness, f.delta, f.dist_projection, f.penalty, f.length_tra] {
        assert!(v.is_finite(), "{name} seed {seed}: {f:?}");
    }
    assert!(e.diagnostics.max_speed < 2.0, "{name} seed {seed}: {} m/s", e.diagnostics.max_speed);
    assert!(e.result.trajectory.iter().all(|s| s.z > 0.0 && s.z < 0.15), "{name} seed {seed}");
    assert_eq!(e.result.sim_seconds, 60.0);
    e
}

/// 20 random controllers per robot: every evaluation completes, valid, with finite fitness,
/// no explosion, and every hinge within its range (up to a small solver tolerance). (Gentler
/// than the bang-bang ones below; 50 a robot took some 120 s of CI's 30 minutes.)
#[test]
fn twenty_random_controllers_per_robot_stay_sane() {
    on_every_robot(|name| {
        let mut worst_angle: f64 = 0.0;
        for seed in 1..=20 {
            let e = evaluate_sanely(name, seed, &request(name, seed));
            worst_angle = worst_angle.max(e.diagnostics.max_hinge_angle);
        }
        eprintln!("{name}: largest hinge angle {:.4} rad", worst_angle);
        assert!(
            worst_angle < 45f64.to_radians() + 0.02,
            "{name}: a hinge reached {worst_angle} rad"
        );
    });
}

/// 20 saturated, bang-bang controllers per robot (`controller::bang_bang`, like the learner's
/// champions: states at the CPG's clamp, every command a square wave between the limits): the
/// same sanity as for gentle controllers, and the commands are checked to be bang-bang.
#[test]
fn twenty_bang_bang_controllers_per_robot_stay_sane() {
    on_every_robot(|name| {
        let body = robot_file::builtin(name).unwrap();
        let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
        let (mut worst_angle, mut fastest, mut at_limit, mut amplitude): (
            f64,
            f64,
            Vec<f64>,
            Vec<f64>,
        ) = (0.0, 0.0, Vec::new(), Vec::new());
        for seed in 1..=20 {
            let req = EvaluationRequest {
                controller: controller::bang_bang(&body, &layout, seed),
                body: body.clone(),
                target_deg: 0.0,
                profile: SimProfile::default(),
            };
            let report = sim::oscillation::analyse(&body, &layout, &req.controller, &req.profile);
            at_limit.extend(report.hinges.iter().map(|h| h.at_limit_share));
            amplitude.extend(report.hinges.iter().map(|h| h.amplitude_deg));
            let e = evaluate_sanely(name, seed, &req);
            worst_angle = worst_angle.max(e.diagnostics.max_hinge_angle);
            fastest = fastest.max(e.diagnostics.max_speed);
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (at_limit, amplitude) = (median(at_limit), median(amplitude));
        eprintln!(
            "{name}: largest hinge angle {worst_angle:.4} rad, fastest core {fastest:.3} m/s, median command amplitude {amplitude:.1}°, median share of the time at the nearer-held limit {at_limit:.2}"
        );
        // Bang-bang: a full swing, and most of the time at one limit or the other
        // (the larger of the two shares is then about a half).
        assert!(
            amplitude >= 44.9 && at_limit >= 0.35,
            "{name}: the controllers are not bang-bang (median amplitude {amplitude}°, at a limit {at_limit})"
        );
        assert!(
            worst_angle < 45f64.to_radians() + 0.02,
            "{name}: a hinge reached {worst_angle} rad"
        );
    });
}

/// The same request gives a bit-identical trajectory, every time.
#[test]
fn evaluations_are_bit_identical() {
    for name in ["spider9", "babyC"] {
        let req = request(name, 3);
        let a = evaluate(&req).unwrap();
        let b = evaluate(&req).unwrap();
        let bits = |r: &protocol::EvaluationResult| -> Vec<u64> {
            r.trajectory
                .iter()
                .flat_map(|s| [s.t, s.x, s.y, s.z, s.heading])
                .map(f64::to_bits)
                .collect()
        };
        assert_eq!(bits(&a), bits(&b), "{name}");
        assert_eq!(a.fitness.unwrap().fitness.to_bits(), b.fitness.unwrap().fitness.to_bits());
        assert_ne!(
            bits(&a),
            bits(&evaluate(&request(name, 4)).unwrap()),
            "another controller differs"
        );
    }
}

/// Physics gone wrong is an invalid result with a reason, never a panic or a NaN fitness.
#[test]
fn broken_physics_ends_as_an_invalid_result() {
    // Gravity beyond f32's range: the state turns non-finite in the first step.
    let mut req = request("spider9", 1);
    req.profile.physics.gravity = 1e39;
    let r = evaluate(&req).unwrap();
    assert!(r.fitness.is_none());
    assert_eq!(r.score(), f64::NEG_INFINITY);
    let protocol::Validity::Invalid(reason) = &r.validity else { panic!("{:?}", r.validity) };
    assert!(reason.contains("non-finite"), "{reason}");

    // A speed limit no walking robot can keep: declared exploded, with the time.
    let mut req = request("gecko7", 1);
    req.profile.validity.max_speed = 0.01;
    let r = evaluate(&req).unwrap();
    let protocol::Validity::Invalid(reason) = &r.validity else { panic!("{:?}", r.validity) };
    assert!(reason.contains("exploded") && reason.contains("t = "), "{reason}");

    // A ceiling below the core: declared as having left the ground.
    let mut req = request("babyA", 1);
    req.profile.validity.max_core_height = 0.01;
    let protocol::Validity::Invalid(reason) = evaluate(&req).unwrap().validity else { panic!() };
    assert!(reason.contains("left the ground"), "{reason}");
}

/// Trajectories are sampled at 10 Hz from T0 and include every path-sampling instant.
#[test]
fn trajectories_sample_at_ten_hertz_and_at_every_path_instant() {
    let mut req = request("spider9", 2);
    req.profile.timing.duration_seconds = 7.0;
    req.profile.timing.path_interval_fraction = 0.3; // every 2.1 s
    let r = evaluate(&req).unwrap();
    let t: Vec<f64> = r.trajectory.iter().map(|s| s.t).collect();
    assert_eq!(t[0], 0.0);
    assert_eq!(*t.last().unwrap(), 7.0);
    assert!(t.windows(2).all(|w| w[1] > w[0] && w[1] - w[0] <= 0.1 + 1e-9));
    for k in 0..=3 {
        let at = 2.1 * k as f64;
        assert!(t.iter().any(|&x| (x - at).abs() < 1e-9), "no sample at {at}");
    }
}

/// Modules that are not attached to each other collide. Two legs on adjacent faces of one
/// brick, swung towards each other, stop on contact; without self-collisions they pass through.
/// Within ±45° such legs end parallel and apart (as do the nine robots' legs), so this test
/// widens the hinge range to ±80° to make them cross.
#[test]
fn legs_swung_into_each_other_collide() {
    let yaml = "body:
  id: Core
  type: Core
  children:
    0:
      id: Hub
      type: FixedBrick
      children:
        1: {id: HipA, type: ActiveHinge, orientation: 90, children: {1: {id: FootA, type: FixedBrick, orientation: -90}}}
        2: {id: HipB, type: ActiveHinge, orientation: 90, children: {1: {id: FootB, type: FixedBrick, orientation: -90}}}
";
    let body = protocol::revolve::parse(yaml, "pair.yaml", "pair").unwrap();
    let layout = Layout::new(&body, &Default::default(), Default::default()).unwrap();
    let mut profile = SimProfile::default();
    profile.timing.duration_seconds = 12.0;
    profile.servo.range_deg = 80.0;
    let request = EvaluationRequest {
        controller: controller::random(&body, &layout, 1),
        body,
        target_deg: 0.0,
        profile,
    };
    let swing = |self_collisions: bool, a: f64, b: f64| {
        let mut r = request.clone();
        r.profile.physics.self_collisions = self_collisions;
        let e = evaluate_fixed_targets(&r, &[a, b]).unwrap();
        assert!(e.result.fitness.is_some(), "{:?}", e.result.validity);
        let last = |k: usize| *e.diagnostics.hinge_angles[k].last().unwrap();
        (last(0), last(1))
    };
    let q = 75f64.to_radians();
    let mut blocked = 0;
    for (a, b) in [(q, q), (q, -q), (-q, q), (-q, -q)] {
        let (fa, fb) = swing(false, a, b);
        assert!(
            (fa - a).abs() < 0.03 && (fb - b).abs() < 0.03,
            "without self-collisions every swing completes"
        );
        let (fa, fb) = swing(true, a, b);
        if (fa - a).abs() > 0.1 || (fb - b).abs() > 0.1 {
            blocked += 1;
        }
    }
    assert_eq!(blocked, 1, "exactly the swing of the two legs towards each other is blocked");
}
