//! The workers: followed by their liveliness tokens, one dispatch task per slot, and one
//! attempt of one job.

use super::queue::Delivery;
use super::queue::{Failure, PendingJob, Shared, WorkerState, next_job, requeue};
use protocol::keys;
use protocol::wire::{self, Job, JobId, JobResult, PROTOCOL_VERSION};
use std::sync::Arc;
use std::time::{Duration, Instant};

use zenoh::query::{ConsolidationMode, QueryTarget};
use zenoh::sample::SampleKind;

/// Follows the workers' liveliness tokens: a Put opens slots, a Delete closes them.
pub(super) async fn watch_workers(
    session: zenoh::Session,
    shared: Arc<Shared>,
    subscriber: zenoh::pubsub::Subscriber<
        zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>,
    >,
) {
    let cluster = shared.options.cluster.clone();
    while let Ok(sample) = subscriber.recv_async().await {
        let key = sample.key_expr().as_str().to_string();
        let token = match keys::parse_worker_token(&cluster, &key) {
            Ok(t) if t.version == PROTOCOL_VERSION => match admit(&shared, &key, &t) {
                true => t,
                false => continue,
            },
            Ok(t) => {
                reject_once(
                    &shared,
                    &key,
                    &format!(
                        "worker {} speaks protocol version {}, this coordinator {PROTOCOL_VERSION}: ignored",
                        t.zid, t.version
                    ),
                );
                continue;
            }
            Err(e) => {
                reject_once(&shared, &key, &format!("ignoring a malformed worker token: {e}"));
                continue;
            }
        };
        let mut state = shared.state.lock().expect("cluster state");
        let worker = state.workers.entry(token.zid.clone()).or_insert(WorkerState {
            slots: token.slots,
            alive: false,
            epoch: 0,
            busy: 0,
        });
        worker.epoch += 1;
        let epoch = worker.epoch;
        match sample.kind() {
            SampleKind::Put => {
                worker.alive = true;
                worker.slots = token.slots;
                drop(state);
                tracing::info!(zid = %token.zid, slots = token.slots, "worker joined");
                tokio::spawn(open_slots(session.clone(), shared.clone(), token, epoch));
            }
            SampleKind::Delete => {
                worker.alive = false;
                drop(state);
                tracing::info!(zid = %token.zid, "worker left");
                shared.wake.notify_waiters();
            }
        }
    }
}

/// What becomes of a worker of this protocol that announces itself.
#[derive(Debug, PartialEq)]
pub(super) enum Admission {
    Admit,
    /// Admitted, with a warning to log once.
    AdmitWarned(String),
    /// Refused, with the error to log once.
    Refuse(String),
    /// Quarantined earlier: no work, whatever its token says.
    Quarantined,
}

/// The rule: a worker's build fingerprint must equal this coordinator's (or mixed builds be
/// allowed), and it must not be quarantined.
pub(super) fn admission(
    own: &protocol::Fingerprint,
    token: &keys::WorkerToken,
    allow_mixed_builds: bool,
    quarantined: bool,
) -> Admission {
    let Some(theirs) = &token.fingerprint else {
        return Admission::Refuse(format!(
            "worker {}: its token has no build fingerprint: ignored",
            token.zid
        ));
    };
    if quarantined {
        return Admission::Quarantined;
    }
    let differences = own.differences(theirs);
    if differences.is_empty() {
        return Admission::Admit;
    }
    let what = differences.join(", ");
    if allow_mixed_builds {
        Admission::AdmitWarned(format!(
            "worker {} is another build ({what}): given work, as --allow-mixed-builds says; results checked against this build's are its only guard",
            token.zid
        ))
    } else {
        Admission::Refuse(format!(
            "worker {} is another build ({what}): ignored, as its results may differ from this build's; --allow-mixed-builds gives it work anyway",
            token.zid
        ))
    }
}

/// Applies [`admission`], logging what it says; true if the worker may have work.
fn admit(shared: &Shared, key: &str, token: &keys::WorkerToken) -> bool {
    let quarantined = shared.state.lock().expect("cluster state").quarantined.contains(&token.zid);
    match admission(&shared.fingerprint, token, shared.options.allow_mixed_builds, quarantined) {
        Admission::Admit => true,
        Admission::AdmitWarned(warning) => {
            if shared.state.lock().expect("cluster state").reported.insert(key.to_string()) {
                tracing::warn!("{warning}");
            }
            true
        }
        Admission::Refuse(error) => {
            reject_once(shared, key, &error);
            false
        }
        Admission::Quarantined => {
            tracing::warn!(zid = %token.zid, "a quarantined worker announced itself again: it gets no work");
            false
        }
    }
}

pub(super) fn reject_once(shared: &Shared, key: &str, message: &str) {
    let mut state = shared.state.lock().expect("cluster state");
    if state.reported.insert(key.to_string()) {
        state.stats.rejected += 1;
        tracing::error!("{message}");
    }
}

/// Declares the querier for a worker's key and starts one task per slot.
pub(super) async fn open_slots(
    session: zenoh::Session,
    shared: Arc<Shared>,
    token: keys::WorkerToken,
    epoch: u64,
) {
    let key = keys::worker_jobs(&shared.options.cluster, &token.zid);
    let querier = match session
        .declare_querier(key.clone())
        .target(QueryTarget::BestMatching)
        .consolidation(ConsolidationMode::None)
        .timeout(shared.options.job_timeout)
        .await
    {
        Ok(q) => Arc::new(q),
        Err(e) => {
            tracing::error!("cannot query {key}: {e}");
            return;
        }
    };
    // The token is declared after the queryable, so it should be routable already; wait for
    // the matching status anyway rather than lose the first jobs (ZENOH.md §1.5).
    if !querier.matching_status().await.is_ok_and(|m| m.matching())
        && let Ok(listener) = querier.matching_listener().await
    {
        let _ = tokio::time::timeout(Duration::from_secs(5), async {
            while let Ok(status) = listener.recv_async().await {
                if status.matching() {
                    break;
                }
            }
        })
        .await;
    }
    for _ in 0..token.slots {
        tokio::spawn(slot(shared.clone(), querier.clone(), token.zid.clone(), epoch));
    }
}

/// One worker slot: takes jobs and sends them to the worker until it leaves or fails.
pub(super) async fn slot(
    shared: Arc<Shared>,
    querier: Arc<zenoh::query::Querier<'static>>,
    zid: String,
    epoch: u64,
) {
    let mut empties = 0u32;
    while let Some(job) = next_job(&shared, &zid, epoch).await {
        let outcome = attempt(&shared, &querier, &job).await;
        // The lock is taken and released in this block: it must not be held across an await.
        let (failure, worker_alive) = {
            let mut state = shared.state.lock().expect("cluster state");
            if let Some(w) = state.workers.get_mut(&zid) {
                w.busy -= 1;
            }
            let worker_alive = state.workers.get(&zid).is_some_and(|w| w.alive && w.epoch == epoch);
            match outcome {
                Ok(result) => {
                    state.stats.completed += 1;
                    state.recent.push_back(Instant::now());
                    let _ = job.deliver.send(Delivery::Result {
                        individual: job.individual,
                        attempt: job.attempt,
                        zid: zid.clone(),
                        result: Box::new(result),
                    });
                    (None, worker_alive)
                }
                Err(failure) => {
                    state.stats.requeued += 1;
                    requeue(&mut state, job, &zid, &failure, shared.options.max_attempts);
                    (Some(failure), worker_alive)
                }
            }
        };
        let Some(failure) = failure else {
            empties = 0;
            continue;
        };
        shared.wake.notify_waiters();
        match failure {
            // The worker is stopping: send it nothing more, on any of its slots, without
            // waiting for its token's Delete (it hands back whatever arrives meanwhile).
            Failure::HandedBack => {
                if let Some(w) = shared
                    .state
                    .lock()
                    .expect("cluster state")
                    .workers
                    .get_mut(&zid)
                    .filter(|w| w.epoch == epoch)
                {
                    w.alive = false;
                }
                return;
            }
            // The worker left (its Delete follows) or is not routable yet (#2767): back off,
            // and give up the slot if it keeps happening.
            Failure::Empty if worker_alive && empties < 5 => {
                empties += 1;
                tokio::time::sleep(Duration::from_millis(100 << empties)).await;
            }
            Failure::Empty => return,
            // A worker that answers garbage gets no more work on this slot.
            Failure::Bad(_) => {
                tracing::warn!(%zid, "retiring a worker slot: {}", failure.reason());
                return;
            }
            // A worker that missed a deadline may only be paused (swapping, stopped for a
            // while): the slot takes work again once the worker answers a probe.
            Failure::Timeout => {
                tracing::warn!(%zid, "pausing a worker slot: {}; probing the worker until it answers", failure.reason());
                if !wait_until_it_answers(&shared, &querier, &zid, epoch).await {
                    return;
                }
                tracing::info!(%zid, "the worker answers again: its slot takes work again");
                shared.state.lock().expect("cluster state").stats.resumed += 1;
            }
        }
    }
}

/// Probes a worker, with a growing pause between probes, until it answers (true) or leaves,
/// is quarantined or the cluster closes (false).
async fn wait_until_it_answers(
    shared: &Shared,
    querier: &zenoh::query::Querier<'static>,
    zid: &str,
    epoch: u64,
) -> bool {
    let mut pause = Duration::from_millis(500);
    loop {
        tokio::time::sleep(pause).await;
        {
            let state = shared.state.lock().expect("cluster state");
            let current = state.workers.get(zid).is_some_and(|w| w.alive && w.epoch == epoch);
            if state.closing || !current || state.quarantined.contains(zid) {
                return false;
            }
        }
        let Ok(bytes) = wire::encode(&wire::Probe) else { return false };
        if let Ok(replies) = querier.get().payload(bytes).await {
            while let Ok(reply) = replies.recv_async().await {
                if reply
                    .result()
                    .is_ok_and(|s| wire::decode::<wire::Probe>(&s.payload().to_bytes()).is_ok())
                {
                    return true;
                }
            }
        }
        pause = (pause * 2).min(Duration::from_secs(30));
    }
}

/// Sends one job and reads what comes back.
async fn attempt(
    shared: &Shared,
    querier: &zenoh::query::Querier<'static>,
    job: &PendingJob,
) -> Result<JobResult, Failure> {
    let id = {
        let state = shared.state.lock().expect("cluster state");
        JobId {
            experiment: shared.options.experiment.clone(),
            run: state.runs[job.run].name.clone(),
            generation: job.generation,
            individual: job.individual,
            attempt: job.attempt,
        }
    };
    let bytes = wire::encode(&Job { id: id.clone(), request: (*job.request).clone() })
        .map_err(|e| Failure::Bad(e.to_string()))?;
    let replies = querier
        .get()
        .payload(bytes)
        .await
        .map_err(|e| Failure::Bad(format!("the get failed: {e}")))?;
    let mut outcome = Err(Failure::Empty);
    while let Ok(reply) = replies.recv_async().await {
        match reply.result() {
            Ok(sample) => {
                let decoded = wire::decode::<JobResult>(&sample.payload().to_bytes());
                match decoded {
                    Ok(result) if result.id == id && outcome.is_err() => outcome = Ok(result),
                    Ok(result) if result.id == id => {
                        shared.state.lock().expect("cluster state").stats.duplicates += 1
                    }
                    Ok(result) => {
                        outcome = Err(Failure::Bad(format!(
                            "asked for {id}, the worker answered {}",
                            result.id
                        )))
                    }
                    Err(e) => {
                        shared.state.lock().expect("cluster state").stats.rejected += 1;
                        tracing::error!(job = %id, "refused a reply: {e}");
                        outcome = Err(Failure::Bad(format!("an unreadable reply: {e}")));
                    }
                }
            }
            Err(error) => {
                let text = error
                    .payload()
                    .try_to_string()
                    .map(|s| s.into_owned())
                    .unwrap_or_else(|_| "a binary error".into());
                if outcome.is_err() {
                    outcome = Err(match text.as_str() {
                        serve::SHUTTING_DOWN => Failure::HandedBack,
                        "Timeout" => Failure::Timeout,
                        _ => Failure::Bad(format!("the worker answered an error: {text}")),
                    });
                }
            }
        }
    }
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_same_build_gets_work_unless_mixed_builds_are_allowed() {
        let own = sim::fingerprint::of_build();
        let token = |fingerprint: Option<protocol::Fingerprint>| keys::WorkerToken {
            zid: "ab12".into(),
            version: 3,
            slots: 2,
            fingerprint,
        };
        let other = protocol::Fingerprint { source: "0000000000000000".into(), ..own.clone() };
        assert_eq!(admission(&own, &token(Some(own.clone())), false, false), Admission::Admit);
        match admission(&own, &token(Some(other.clone())), false, false) {
            Admission::Refuse(e) => assert!(
                e.contains("another build (source digest 0000000000000000")
                    && e.contains("--allow-mixed-builds"),
                "{e}"
            ),
            a => panic!("{a:?}"),
        }
        assert!(
            matches!(admission(&own, &token(Some(other)), true, false), Admission::AdmitWarned(w) if w.contains("given work"))
        );
        assert!(
            matches!(admission(&own, &token(None), true, false), Admission::Refuse(e) if e.contains("no build fingerprint"))
        );
        assert_eq!(admission(&own, &token(Some(own.clone())), false, true), Admission::Quarantined);
    }
}
