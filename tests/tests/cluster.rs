//! The cluster end to end: a coordinator process and worker processes over loopback TCP.
//! Every distributed run must equal the in-process run of the same seed, bit for bit, and
//! count every evaluation exactly once, whatever happens to the workers.

use harness::*;
use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::Duration;

const GENERATIONS: u32 = 3;
const LONG: u32 = 8;
const POPULATION: u32 = 20;
const RUN_TIMEOUT: Duration = Duration::from_secs(240);

fn dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| scratch("cluster"))
}

/// The in-process reference runs, computed once per test binary.
fn reference(generations: u32) -> PathBuf {
    static SHORT: OnceLock<PathBuf> = OnceLock::new();
    static LONGER: OnceLock<PathBuf> = OnceLock::new();
    let cell = if generations == GENERATIONS { &SHORT } else { &LONGER };
    cell.get_or_init(|| reference_run(generations, dir())).clone()
}

fn runtime() -> tokio::runtime::Runtime {
    // Zenoh needs the multi-thread runtime.
    tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap()
}

#[test]
fn two_processes_equal_the_in_process_run() {
    let port = free_port();
    // The worker starts first and keeps retrying until the coordinator is up.
    let w = worker(dir(), "solo", port, 1, &[]);
    wait_for("the worker to try", RUN_TIMEOUT, || {
        w.log_text().contains("retrying until the coordinator is up")
    });
    let (mut c, out) = coordinator(dir(), "two-processes", GENERATIONS, port, &[]);
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out, &reference(GENERATIONS));
    let rows = assert_counted_once(&out, GENERATIONS, POPULATION);
    assert!(
        rows.iter().filter(|r| r.outcome != "cached").all(|r| r.worker.starts_with("solo/")),
        "all simulated by the one worker"
    );
}

#[test]
fn a_listening_port_of_zero_is_chosen_and_told() {
    // --listen tcp/127.0.0.1:0: any free port; the coordinator says which on stderr and in
    // OUT/listening, where a job script reads it (deploy/slurm/dirloco.sbatch).
    let (mut c, run) = coordinator(dir(), "port-zero", GENERATIONS, 0, &[]);
    let told = run.parent().unwrap().join("listening");
    wait_for("OUT/listening", RUN_TIMEOUT, || told.is_file());
    let endpoint = std::fs::read_to_string(&told).unwrap();
    let port: u16 = endpoint.trim().strip_prefix("tcp/127.0.0.1:").unwrap().parse().unwrap();
    assert_ne!(port, 0, "{endpoint}");
    let _w = worker(dir(), "port-zero-worker", port, 2, &[]);
    c.wait_success(RUN_TIMEOUT);
    assert!(c.log_text().contains(&format!("listening for workers on tcp/127.0.0.1:{port}")));
    assert_same_run(&run, &reference(GENERATIONS));
}

#[test]
fn three_workers_give_the_same_run_as_one() {
    let port = free_port();
    let (mut c, out) = coordinator(dir(), "three-workers", GENERATIONS, port, &[]);
    let _w: Vec<Proc> = (0..3).map(|i| worker(dir(), &format!("trio{i}"), port, 1, &[])).collect();
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out, &reference(GENERATIONS));
    assert_counted_once(&out, GENERATIONS, POPULATION);
}

#[test]
fn a_killed_worker_loses_nothing() {
    let port = free_port();
    let (mut c, out) = coordinator(dir(), "kill", LONG, port, &[]);
    let victim = worker(dir(), "victim", port, 1, &[]);
    let _survivor = worker(dir(), "survivor", port, 1, &[]);
    // Kill -9 in the middle of a generation, once a first one is done.
    wait_for("the first generation", RUN_TIMEOUT, || {
        lines(&out.join("evaluations.csv")) > 1 + POPULATION as usize + 3
    });
    victim.signal(libc::SIGKILL);
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out, &reference(LONG));
    let rows = assert_counted_once(&out, LONG, POPULATION);
    // After the victim's last row, the survivor evaluates (counted from there, not over the
    // whole run, where its earlier rows would pass this without any taking over).
    let last_victim =
        rows.iter().rposition(|r| r.worker.starts_with("victim/")).expect("the victim had work");
    let after_kill = rows[last_victim + 1..]
        .iter()
        .filter(|r| r.worker.starts_with("survivor/") && r.outcome == "accepted")
        .count();
    assert!(after_kill > 0, "the survivor took over");
}

#[test]
fn a_hung_worker_loses_its_jobs_at_the_deadline() {
    let port = free_port();
    let (mut c, out) = coordinator(dir(), "hang", LONG, port, &["--eval-timeout", "2"]);
    let hung = worker(dir(), "hung", port, 1, &[]);
    let _healthy = worker(dir(), "healthy", port, 1, &[]);
    wait_for("the first generation", RUN_TIMEOUT, || {
        lines(&out.join("evaluations.csv")) > 1 + POPULATION as usize
    });
    // A frozen process keeps its connection: only the deadline can take its job back.
    hung.signal(libc::SIGSTOP);
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out, &reference(LONG));
    let rows = assert_counted_once(&out, LONG, POPULATION);
    assert!(
        rows.iter().any(|r| r.outcome.contains("deadline")),
        "the hung worker's job was re-queued at its deadline: {:?}",
        rows.iter().filter(|r| r.outcome != "accepted").collect::<Vec<_>>()
    );
}

#[test]
fn a_paused_worker_gets_work_again_once_it_answers() {
    let port = free_port();
    let (mut c, out) = coordinator(dir(), "pause", LONG, port, &["--eval-timeout", "2"]);
    let paused = worker(dir(), "paused", port, 1, &[]);
    let _steady = worker(dir(), "steady", port, 1, &[]);
    wait_for("the first generation", RUN_TIMEOUT, || {
        lines(&out.join("evaluations.csv")) > 1 + POPULATION as usize
    });
    // Paused for less than Zenoh's 10 s lease: the worker stays connected, misses the
    // deadline, and then answers again.
    paused.signal(libc::SIGSTOP);
    // The log, not dispatch.csv, which is written out at the end of each generation.
    wait_for("the paused worker's deadline", RUN_TIMEOUT, || {
        c.log_text().contains("pausing a worker slot")
    });
    paused.signal(libc::SIGCONT);
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out, &reference(LONG));
    let rows = assert_counted_once(&out, LONG, POPULATION);
    // A re-queue row names the worker by its Zenoh id only. Under load the steady worker may
    // miss a 2 s deadline too, so the paused worker's own deadline row is looked for.
    let zid = rows
        .iter()
        .find_map(|r| r.worker.strip_prefix("paused/"))
        .expect("the paused worker had work")
        .to_string();
    let missed = rows
        .iter()
        .position(|r| r.outcome.contains("deadline") && r.worker == zid)
        .unwrap_or_else(|| panic!("the paused worker {zid} missed no deadline: {rows:?}"));
    assert!(
        rows[missed + 1..]
            .iter()
            .any(|r| r.worker.starts_with("paused/") && r.outcome == "accepted"),
        "the paused worker got work again after its deadline"
    );
    assert!(c.log_text().contains("the worker answers again"), "{}", c.log_text());
}

#[test]
fn a_worker_with_wrong_results_is_caught_and_the_run_stays_honest() {
    let port = free_port();
    // Every result checked, so that the liar's first wrong one is certainly caught.
    let (mut c, out) = coordinator(dir(), "liar", LONG, port, &["--verify-share", "1"]);
    let _honest = worker(dir(), "honest", port, 1, &[]);
    // Every second result of the liar is one ulp off: a build whose physics differs by a bit.
    let _liar = worker(dir(), "liar", port, 1, &["--lie-every", "2"]);
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out, &reference(LONG));
    let rows = assert_counted_once(&out, LONG, POPULATION);
    let wrong: Vec<&Attempt> = rows.iter().filter(|r| r.outcome.starts_with("wrong")).collect();
    assert_eq!(wrong.len(), 1, "one wrong result, then the liar had no more work: {wrong:?}");
    assert!(wrong[0].worker.starts_with("liar/"), "{wrong:?}");
    // After the catch, the liar's results (at most the one in flight) were redone, not kept.
    let caught = rows.iter().position(|r| r.outcome.starts_with("wrong")).unwrap();
    let later: Vec<&Attempt> = rows[caught + 1..]
        .iter()
        .filter(|r| r.worker.starts_with("liar/") && r.outcome == "accepted")
        .collect();
    assert!(later.len() <= 1, "the quarantined liar kept getting work: {later:?}");
    for r in later {
        assert!(
            rows.iter().any(|x| (x.generation, x.individual) == (r.generation, r.individual)
                && x.outcome.starts_with("redone")),
            "{r:?} was kept"
        );
    }
    assert!(
        rows.iter().any(|r| r.worker.starts_with("honest/") && r.outcome == "verified"),
        "the honest worker's results were checked and passed"
    );
    let log = c.log_text();
    assert!(
        log.contains("a wrong result") && log.contains("quarantined"),
        "the coordinator said what happened:\n{log}"
    );
}

#[test]
fn a_worker_that_starts_late_joins() {
    let port = free_port();
    let (mut c, out) = coordinator(dir(), "late", LONG, port, &[]);
    let _early = worker(dir(), "early", port, 1, &[]);
    wait_for("the first generation", RUN_TIMEOUT, || lines(&out.join("generations.csv")) > 1);
    let _late = worker(dir(), "late", port, 1, &[]);
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out, &reference(LONG));
    let rows = assert_counted_once(&out, LONG, POPULATION);
    assert!(
        rows.iter().any(|r| r.worker.starts_with("late/") && r.outcome == "accepted"),
        "the late worker got work"
    );
}

#[test]
fn workers_reconnect_to_a_restarted_coordinator() {
    let port = free_port();
    let (first, out1) = coordinator(dir(), "restart-1", LONG, port, &[]);
    let _w = worker(dir(), "faithful", port, 1, &[]);
    wait_for("the first coordinator's first generation", RUN_TIMEOUT, || {
        lines(&out1.join("generations.csv")) > 1
    });
    first.signal(libc::SIGKILL);
    drop(first);
    // The same worker process, never restarted, serves the new coordinator on the same port.
    let (mut second, out2) = coordinator(dir(), "restart-2", GENERATIONS, port, &[]);
    second.wait_success(RUN_TIMEOUT);
    assert_same_run(&out2, &reference(GENERATIONS));
    let rows = assert_counted_once(&out2, GENERATIONS, POPULATION);
    assert!(
        rows.iter().filter(|r| r.outcome != "cached").all(|r| r.worker.starts_with("faithful/"))
    );
}

#[test]
fn garbage_and_alien_messages_crash_neither_side() {
    let port = free_port();
    let (mut c, out) = coordinator(dir(), "garbage", LONG, port, &[]);
    let mut w = worker(dir(), "sturdy", port, 1, &[]);
    let rt = runtime();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let refusals = rt.block_on(async {
        let s = client(&endpoint).await.unwrap();
        let zids = wait_for_workers(&s, "test", 1, Duration::from_secs(30)).await.unwrap();
        let jobs = protocol::keys::worker_jobs("test", &zids[0]);

        // Tokens the coordinator must ignore: malformed, another version.
        let _t1 = s.liveliness().declare_token("dirloco/test/workers/junk").await.unwrap();
        let _t2 = s.liveliness().declare_token("dirloco/test/workers/ffff/99/4").await.unwrap();
        // Our protocol, another build: refused before it gets any job.
        let other = protocol::Fingerprint {
            rapier: "0.35.0+enhanced-determinism".into(),
            ..sim::fingerprint::of_build()
        };
        let _t4 = s
            .liveliness()
            .declare_token(protocol::keys::worker_token(
                "test",
                "eeee",
                protocol::wire::PROTOCOL_VERSION,
                4,
                &other,
            ))
            .await
            .unwrap();
        // A worker of our version that answers garbage, then one that answers another version.
        let me = s.zid().to_string();
        let q = s
            .declare_queryable(protocol::keys::worker_jobs("test", &me))
            .complete(true)
            .await
            .unwrap();
        let _t3 = s
            .liveliness()
            .declare_token(protocol::keys::worker_token(
                "test",
                &me,
                protocol::wire::PROTOCOL_VERSION,
                2,
                &sim::fingerprint::of_build(),
            ))
            .await
            .unwrap();
        let liar = tokio::spawn(async move {
            let mut n = 0u32;
            while let Ok(query) = q.recv_async().await {
                let payload: Vec<u8> = if n.is_multiple_of(2) {
                    vec![0xde, 0xad, 0xbe, 0xef]
                } else {
                    vec![42, 0, 1, 2, 3]
                };
                let _ = query.reply(query.key_expr().clone(), payload).await;
                n += 1;
            }
        });
        // Garbage, a result where a job belongs, and another version, sent to the real worker.
        let mut refusals = Vec::new();
        for payload in [vec![1u8, 2, 3], vec![], vec![1, 1, 0, 0], vec![77, 0, 9, 9, 9]] {
            let replies =
                s.get(&jobs).payload(payload).timeout(Duration::from_secs(10)).await.unwrap();
            while let Ok(reply) = replies.recv_async().await {
                match reply.result() {
                    Err(e) => refusals.push(e.payload().try_to_string().unwrap().into_owned()),
                    Ok(_) => panic!("the worker accepted garbage"),
                }
            }
        }
        // Garbage where generation summaries are published.
        s.put("dirloco/test/runs/x/generation", vec![0xffu8; 16]).await.unwrap();
        (refusals, liar, s, [_t1, _t2, _t3, _t4])
    });
    let (refusals, liar, session, tokens) = refusals;
    assert_eq!(refusals.len(), 4);
    assert!(refusals.iter().all(|r| r.starts_with("refused:")), "{refusals:?}");
    assert!(refusals.iter().any(|r| r.contains("protocol version 77")), "{refusals:?}");
    c.wait_success(RUN_TIMEOUT);
    assert!(w.running(), "the worker survived");
    assert_same_run(&out, &reference(LONG));
    assert_counted_once(&out, LONG, POPULATION);
    let log = c.log_text();
    assert!(
        log.contains("malformed worker token") && log.contains("protocol version 99"),
        "the coordinator named the bad tokens:\n{log}"
    );
    assert!(
        log.contains(
            "worker eeee is another build (rapier 0.35.0+enhanced-determinism (here 0.36.1"
        ),
        "the coordinator named what differs in the other build:\n{log}"
    );
    assert!(
        !dispatch(&out).iter().any(|r| r.worker.contains("eeee")),
        "the other build got no job"
    );
    assert!(
        log.contains("retiring a worker slot"),
        "the coordinator stopped using the worker that answers garbage:\n{log}"
    );
    rt.block_on(async {
        drop(tokens);
        liar.abort();
        let _ = session.close().await;
    });
}

#[test]
fn several_targets_on_the_coordinators_own_workers() {
    // The default setup of one machine: no --listen, local workers over the same keys.
    let out = dir().join("targets");
    let mut args = experiment_args(GENERATIONS, &out);
    let t = args.iter().position(|a| a == "--target").unwrap();
    args[t + 1] = "-20,20".into();
    args.extend(["--local-workers".into(), "2".into()]);
    let mut c = Proc::start("targets", &bin("coordinator"), &args, &dir().join("targets.log"));
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out.join("spider9_t20_s3"), &reference(GENERATIONS));
    let other = out.join("spider9_t-20_s3");
    assert_counted_once(&other, GENERATIONS, POPULATION);
    assert!(
        std::fs::read_to_string(other.join("config.toml")).unwrap().contains("target_deg = -20.0")
    );
}

#[test]
fn a_worker_stopped_by_sigterm_finishes_its_jobs_and_exits() {
    let port = free_port();
    let (mut c, out) = coordinator(dir(), "sigterm", LONG, port, &[]);
    // It holds its results until SIGTERM, so it certainly has jobs in progress when the
    // signal comes, and its replies race the coordinator's view of its leaving.
    let mut leaving = worker(dir(), "leaving", port, 2, &["--hold-until-stop"]);
    let _staying = worker(dir(), "staying", port, 1, &[]);
    wait_for("the leaving worker to hold two jobs", RUN_TIMEOUT, || {
        leaving.log_text().matches("holding the result until the stop").count() == 2
    });
    leaving.signal(libc::SIGTERM);
    leaving.wait_success(Duration::from_secs(60));
    let log = leaving.log_text();
    assert!(
        log.contains("in_progress=2") && log.contains("stopped"),
        "it stopped with its two jobs in progress:\n{log}"
    );
    c.wait_success(RUN_TIMEOUT);
    assert_same_run(&out, &reference(LONG));
    let rows = assert_counted_once(&out, LONG, POPULATION);
    // The two jobs it held were answered, and nothing it had taken was lost: every later
    // job was handed back.
    let answered =
        rows.iter().filter(|r| r.worker.starts_with("leaving/") && r.outcome == "accepted").count();
    assert_eq!(answered, 2, "the held jobs were answered: {rows:?}");
    let lost: Vec<&Attempt> = rows.iter().filter(|r| r.outcome.contains("no reply")).collect();
    assert!(lost.is_empty(), "jobs lost by a worker that stopped cleanly: {lost:?}");
}
