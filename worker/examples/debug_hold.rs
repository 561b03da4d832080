use protocol::{EvaluationRequest, Layout, SimProfile, robot_file};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("spider9");
    let body = robot_file::builtin(name).unwrap();
    let layout = Layout::new(&body, &Default::default()).unwrap();
    let mut profile = SimProfile::default();
    for kv in &args[2..] {
        let (k, v) = kv.split_once('=').unwrap();
        match k {
            "hz" => profile.physics.step_hz = v.parse().unwrap(),
            "sub" => profile.physics.substeps = v.parse().unwrap(),
            "arm" => profile.physics.hinge_armature = v.parse().unwrap(),
            "pgs" => profile.physics.solver_iterations = v.parse().unwrap(),
            "lu" => profile.physics.length_unit = v.parse().unwrap(),
            "k" => profile.servo.velocity_stiffness = v.parse().unwrap(),
            "sc" => profile.physics.self_collisions = v.parse().unwrap(),
            "imp" => profile.physics.joints = protocol::JointModel::Impulse,
            "dur" => profile.timing.duration_seconds = v.parse().unwrap(),
            _ => panic!("{k}"),
        }
    }
    let req = EvaluationRequest { controller: worker::controller::random(&body, &layout, 1), body, target_deg: 0.0, profile };
    let tgt: f64 = std::env::var("TGT").ok().map(|v| v.parse().unwrap()).unwrap_or(0.0); let zeros = vec![tgt; req.body.hinges().len()];
    let t0 = std::time::Instant::now(); let e = worker::evaluate::evaluate_fixed_targets(&req, &zeros).unwrap(); println!("wall {:.3}", t0.elapsed().as_secs_f64());
    for s in e.result.trajectory.iter().step_by(50) {
        println!("t {:5.1} x {:+.5} y {:+.5} z {:.5} h {:+.4}", s.t, s.x, s.y, s.z, s.heading);
    }
    let a = &e.diagnostics.hinge_angles;
    for (i, h) in a.iter().enumerate() {
        println!("hinge {i}: first {:+.5} last {:+.5} max {:.5}", h[0], h[h.len()-1], h.iter().fold(0f64, |m, v| m.max(v.abs())));
    }
    println!("{:?}", e.result.validity);
}
