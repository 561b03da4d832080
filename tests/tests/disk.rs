//! A full disk in the middle of a run: the coordinator stops with an error that names the
//! file and says what to do, its checkpoint intact, and `--resume` once there is room again
//! gives the run an undisturbed one gives, bit for bit. `#[ignore]`d: mounting the small
//! tmpfs needs root (`.ci/run` runs it as root).

use harness::*;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const GENERATIONS: u32 = 8;

/// A small tmpfs, unmounted when dropped.
struct SmallDisk(PathBuf);

impl SmallDisk {
    fn mount(dir: &Path, megabytes: u32) -> SmallDisk {
        std::fs::create_dir_all(dir).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={megabytes}M"), "tmpfs"])
            .arg(dir)
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "mounting a tmpfs at {} failed: this test needs root", dir.display());
        SmallDisk(dir.to_path_buf())
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// Writes zeros into `path` until the disk is full.
fn fill(path: &Path) {
    let mut f = std::fs::File::create(path).unwrap();
    let chunk = vec![0u8; 64 * 1024];
    while f.write_all(&chunk).is_ok() {}
    let _ = f.sync_all();
}

#[test]
#[ignore = "needs root, to mount a small tmpfs; .ci/run runs it"]
fn a_full_disk_stops_the_run_cleanly_and_resume_continues_it_exactly() {
    let dir = scratch("disk");
    let reference = reference_run(GENERATIONS, &dir);
    let disk = SmallDisk::mount(&dir.join("small"), 16);
    let out = disk.0.join("out");
    let mut args = experiment_args(GENERATIONS, &out);
    args.extend(["--local-workers".into(), "2".into()]);
    let mut c = Proc::start("coordinator", &bin("coordinator"), &args, &dir.join("full.log"));
    let run = out.join(RUN);
    wait_for("two generations", Duration::from_secs(240), || {
        lines(&run.join("generations.csv")) > 2
    });
    let filler = disk.0.join("filler");
    fill(&filler);
    let status = c.wait(Duration::from_secs(240)).unwrap();
    let log = c.log_text();
    assert!(!status.success(), "the run went on with a full disk:\n{log}");
    assert!(
        log.contains("No space left on device")
            && log.contains("--resume")
            && log.contains("checkpoint"),
        "the error says what happened and what to do:\n{log}"
    );
    assert!(log.contains(&run.display().to_string()), "the error names the run folder:\n{log}");
    assert!(
        lines(&run.join("generations.csv")) <= GENERATIONS as usize,
        "it stopped before the end"
    );

    std::fs::remove_file(&filler).unwrap();
    args.push("--resume".into());
    let mut again =
        Proc::start("coordinator", &bin("coordinator"), &args, &dir.join("resumed.log"));
    again.wait_success(Duration::from_secs(240));
    assert_same_run(&run, &reference);
    drop(disk);
}
