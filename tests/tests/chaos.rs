//! The one-minute chaos soak (`harness::chaos`): workers killed, restarted and paused at
//! random, the coordinator killed twice per suite and resumed, and every suite still equal,
//! bit for bit, to the undisturbed run.

use harness::chaos::{ChaosOptions, soak};
use std::time::Duration;

#[test]
fn a_minute_of_chaos_loses_nothing_and_changes_nothing() {
    let options = ChaosOptions {
        duration: Duration::from_secs(60),
        workers: 4,
        seed: 1,
        out: harness::scratch("chaos"),
        generations: 15,
    };
    let r = soak(&options, &mut |what| eprintln!("chaos: {what}")).unwrap();
    eprintln!("{r:?}");
    assert!(r.differences.is_empty(), "{}", r.differences.join("\n"));
    assert_eq!((r.lost, r.counted_twice), (0, 0));
    assert_eq!(
        r.coordinator_kills,
        2 * r.suites,
        "the coordinator was killed twice in every suite"
    );
    assert!(r.worker_kills + r.worker_pauses >= 10, "the workers were disturbed: {r:?}");
}
