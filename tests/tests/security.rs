//! The shipped TLS, password and ACL configs (deploy/), with certificates made by
//! deploy/make-certs.sh: the right worker serves, a worker with the wrong password is refused,
//! and an observer may watch the generation summaries.

use harness::tls::{config, credentials};
use harness::*;
use std::path::Path;
use std::time::Duration;

const GENERATIONS: u32 = 3;

/// A test-side session from a worker config that gives up after a few seconds.
async fn open(file: &Path, endpoint: &str) -> zenoh::Result<zenoh::Session> {
    let mut c = zenoh::Config::from_file(file)?;
    c.insert_json5("connect/endpoints", &format!(r#"["{endpoint}"]"#))?;
    c.insert_json5("connect/timeout_ms", "3000")?;
    c.insert_json5("connect/exit_on_failure", "true")?;
    zenoh::open(c).await
}

fn secured_cluster(coordinator_file: &str, cluster: &str, acl: bool) {
    let dir = scratch(&format!("security-{cluster}"));
    credentials(&dir, &["localhost", "127.0.0.1"]);
    let reference = reference_run(GENERATIONS, &dir);
    let port = free_port();
    let endpoint = format!("tls/localhost:{port}");
    let coordinator_config = config(&dir, coordinator_file, "coordinator", &[]);
    let good = config(&dir, "worker-tls.json5", "trusted", &[("CHANGE-ME", "right-password")]);
    let bad = config(&dir, "worker-tls.json5", "intruder", &[("CHANGE-ME", "wrong-password")]);

    let out = dir.join("run");
    let mut args = experiment_args(GENERATIONS, &out);
    for a in [
        "--local-workers",
        "0",
        "--cluster",
        cluster,
        "--listen",
        &format!("tls/127.0.0.1:{port}"),
        "--zenoh-config",
        coordinator_config.to_str().unwrap(),
    ] {
        args.push(a.to_string());
    }
    let mut coordinator =
        Proc::start("coordinator", &bin("coordinator"), &args, &dir.join("coordinator.log"));

    let rt =
        tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    // The wrong password, and plain TCP against the TLS listener, are refused at once.
    rt.block_on(async {
        assert!(open(&bad, &endpoint).await.is_err(), "a wrong password must be refused");
        assert!(
            client(&format!("tcp/127.0.0.1:{port}")).await.is_err(),
            "plain TCP must be refused"
        );
    });
    let serve = |name: &str, file: &Path| {
        let args: Vec<String> = [
            "serve",
            "--cluster",
            cluster,
            "--name",
            name,
            "--slots",
            "1",
            "--connect",
            &endpoint,
            "--zenoh-config",
            file.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        Proc::start(name, &bin("worker"), &args, &dir.join(format!("{name}.log")))
    };
    let mut intruder = serve("intruder", &bad);
    // An observer (in the ACL config, one with its own login) watches the summaries.
    let observer_file = config(
        &dir,
        "worker-tls.json5",
        "observer",
        &[("CHANGE-ME", "watching"), ("user: \"worker\"", "user: \"observer\"")],
    );
    let key = protocol::keys::run_generation(cluster, "**");
    let (session, subscriber, impostor) = rt.block_on(async {
        let s = open(&observer_file, &endpoint).await.expect("the observer logs in");
        let sub = s.declare_subscriber(key.as_str()).await.unwrap();
        // Under the ACL an observer cannot pose as a worker: its token never reaches the
        // coordinator, so it is never sent a job (it would never answer).
        let impostor = if acl {
            let zid = s.zid().to_string();
            let q = s
                .declare_queryable(protocol::keys::worker_jobs(cluster, &zid))
                .complete(true)
                .await
                .unwrap();
            let t = s
                .liveliness()
                .declare_token(protocol::keys::worker_token(
                    cluster,
                    &zid,
                    protocol::wire::PROTOCOL_VERSION,
                    4,
                    &sim::fingerprint::of_build(),
                ))
                .await
                .unwrap();
            Some((q, t))
        } else {
            None
        };
        (s, sub, impostor)
    });
    let _worker = serve("trusted", &good);
    coordinator.wait_success(Duration::from_secs(240));
    assert_same_run(&out.join(RUN), &reference);
    let rows = assert_counted_once(&out.join(RUN), GENERATIONS, 20);
    assert!(
        rows.iter().filter(|r| r.outcome != "cached").all(|r| r.worker.starts_with("trusted/")),
        "only the trusted worker evaluated"
    );
    assert!(intruder.running(), "the intruder keeps retrying, refused");
    assert_eq!(
        coordinator.log_text().matches("worker joined").count(),
        1,
        "only the trusted worker joined:\n{}",
        coordinator.log_text()
    );
    let summaries: Vec<String> = std::iter::from_fn(|| subscriber.try_recv().ok().flatten())
        .map(|s| s.payload().try_to_string().unwrap().into_owned())
        .collect();
    assert_eq!(summaries.len(), GENERATIONS as usize, "one summary per generation: {summaries:?}");
    assert!(
        summaries[0].contains("\"generation\":0")
            && summaries[0].contains("\"run\":\"spider9_t20_s3\""),
        "{}",
        summaries[0]
    );
    rt.block_on(async {
        drop(impostor);
        let _ = session.close().await;
    });
}

#[test]
fn tls_and_password_keep_out_a_worker_with_the_wrong_password() {
    secured_cluster("coordinator-tls.json5", "tls", false);
}

#[test]
fn the_acl_config_lets_workers_serve_and_observers_watch() {
    secured_cluster("coordinator-acl.json5", "lab", true);
}
