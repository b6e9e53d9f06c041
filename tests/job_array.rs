//! `icefall sim --shard` as the tasks of a job array would run it, on a tiny animation (a
//! Blender-written 12-piece cracked cube, 32x24 pixels, 2 samples per pixel, 6 frames): the
//! scheduler's variables set by hand, tasks running at once into one folder, refusals, what a
//! killed or cut-short task leaves behind, and `icefall gif` joining the frames.
//! (tools/slurm/test_one_node.sh runs the same on a real one-node Slurm.)

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/blender/cube12_origin_world.dae"
);
const GIF: &str = "cube12_origin_world.gif";
const FRAMES: u64 = 6;

/// The variables a scheduler may set, removed from every run unless a test sets them.
const SCHEDULER_VARS: [&str; 7] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
    "ICEFALL_SHARD_COUNT",
];

/// `icefall sim` of the tiny animation (`frames` frames) into `out`, with extra flags (which may
/// replace the size and the samples) and environment.
fn sim_command(out: &Path, frames: u64, extra: &[&str], env: &[(&str, String)]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_icefall"));
    c.args(["sim", SCENE, "--frames", &frames.to_string()])
        .args(["--fps", "12", "--max-depth", "6", "-q"]);
    for (flag, value) in [("--size", "32x24"), ("--spp", "2")] {
        if !extra.contains(&flag) {
            c.args([flag, value]);
        }
    }
    c.arg("--out").arg(out).args(extra);
    for v in SCHEDULER_VARS {
        c.env_remove(v);
    }
    c.envs(env.iter().map(|(k, v)| (k, v)));
    c
}

fn succeed(o: Output) -> String {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "icefall failed:\n{stderr}");
    String::from_utf8_lossy(&o.stdout).into_owned() + &stderr
}

fn sim(out: &Path, extra: &[&str], env: &[(&str, String)]) -> String {
    succeed(sim_command(out, FRAMES, extra, env).output().unwrap())
}

/// (rendered, kept) from the run's report line.
fn counts(log: &str) -> (u64, u64) {
    let line = log
        .lines()
        .find(|l| l.starts_with("rendered ") && l.contains(", kept "))
        .unwrap_or_else(|| panic!("no report line in:\n{log}"));
    let nums: Vec<u64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .take(2)
        .map(|s| s.parse().unwrap())
        .collect();
    (nums[0], nums[1])
}

fn frame(out: &Path, k: u64) -> PathBuf {
    out.join(format!("frames/frame_{k:04}.png"))
}

/// Every frame's bytes, then the GIF's.
fn all_bytes(out: &Path, frames: u64) -> Vec<Vec<u8>> {
    let mut v: Vec<Vec<u8>> = (1..=frames)
        .map(|k| std::fs::read(frame(out, k)).unwrap())
        .collect();
    v.push(std::fs::read(out.join(GIF)).unwrap());
    v
}

/// Names of the temporaries under `dir` (all levels).
fn partials(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type().unwrap().is_dir() {
            found.extend(partials(&entry.path()));
        } else if name.contains(".partial-") {
            found.push(name);
        }
    }
    found
}

/// Variables of a task's environment.
type Env = [(&'static str, String)];

fn slurm_task(id: u64) -> Vec<(&'static str, String)> {
    vec![
        ("SLURM_ARRAY_TASK_ID", id.to_string()),
        ("SLURM_ARRAY_TASK_MIN", "3".into()),
        ("SLURM_ARRAY_TASK_MAX", "6".into()),
        ("SLURM_ARRAY_TASK_COUNT", "4".into()),
    ]
}

#[test]
fn four_slurm_tasks_at_once_give_the_bytes_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    sim(&whole, &[], &[]);

    // Tasks 3..=6 of an array (IDs need not start at 0), all running at once into one folder.
    let farm = dir.path().join("farm");
    let tasks: Vec<_> = (3..=6)
        .map(|id| {
            sim_command(&farm, FRAMES, &["--shard", "auto"], &slurm_task(id))
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let logs: Vec<String> = tasks
        .into_iter()
        .map(|t| succeed(t.wait_with_output().unwrap()))
        .collect();
    // Interleaved: task 1 of 4 renders frames 1 and 5, task 2 frames 2 and 6, tasks 3 and 4 one each.
    let rendered: Vec<u64> = logs.iter().map(|l| counts(l).0).collect();
    assert_eq!(rendered, [2, 2, 1, 1], "{logs:#?}");
    // The task that completed the animation wrote the GIF (which one depends on timing).
    assert_eq!(all_bytes(&farm, FRAMES), all_bytes(&whole, FRAMES));
    assert_eq!(partials(&farm), Vec::<String>::new());
    assert_eq!(
        std::fs::read(farm.join("trajectory.csv")).unwrap(),
        std::fs::read(whole.join("trajectory.csv")).unwrap()
    );

    // A re-queued task redoes nothing.
    assert_eq!(counts(&sim(&farm, &["--shard", "auto"], &slurm_task(4))), (0, 2));

    // The joining job.
    let joined = dir.path().join("joined.gif");
    let o = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(["gif", farm.join("frames").to_str().unwrap(), "--fps", "12", "-o"])
        .arg(&joined)
        .output()
        .unwrap();
    succeed(o);
    assert_eq!(
        std::fs::read(&joined).unwrap(),
        std::fs::read(whole.join(GIF)).unwrap()
    );

    // A Kubernetes indexed Job of two: JOB_COMPLETION_INDEX from 0, the count from a flag or a
    // variable.
    let k8s = dir.path().join("k8s");
    let index = |i: u64| ("JOB_COMPLETION_INDEX", i.to_string());
    let log = sim(&k8s, &["--shard", "auto", "--shard-count", "2"], &[index(1)]);
    assert_eq!(counts(&log), (3, 0));
    let log = sim(
        &k8s,
        &["--shard", "auto"],
        &[index(0), ("ICEFALL_SHARD_COUNT", "2".into())],
    );
    assert_eq!(counts(&log), (3, 0));
    assert_eq!(all_bytes(&k8s, FRAMES), all_bytes(&whole, FRAMES));
}

#[test]
fn bad_shards_and_output_folders_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let k8s_without_count = [("JOB_COMPLETION_INDEX", "1".to_string())];
    let cases: [(&[&str], &Env, &str); 6] = [
        (
            &["--shard", "0/4"],
            &[],
            "--shard 0/4: K/N needs 1 ≤ K ≤ N (K counts from 1",
        ),
        (&["--shard", "5/4"], &[], "--shard 5/4: K/N needs 1 ≤ K ≤ N"),
        (&["--shard", "x/y"], &[], "--shard x/y: expected K/N"),
        (&["--shard", "auto"], &[], "--shard auto: no job array found"),
        (&["--shard", "auto"], &k8s_without_count, "--shard-count"),
        (
            &["--shard", "auto"],
            &slurm_task(9),
            "task 9 is not one of the 4 IDs from 3",
        ),
    ];
    for (flags, env, expected) in cases {
        let o = sim_command(&out, FRAMES, flags, env).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{flags:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{flags:?}: {err}");
        assert!(err.contains(expected), "{flags:?}: {err}");
        assert!(!out.exists(), "{flags:?} made the output folder before failing");
    }

    // A missing parent (a shared folder not mounted here) is refused before any work, not made.
    let unmounted = dir.path().join("shared/renders/cube");
    let o = sim_command(&unmounted, FRAMES, &[], &[]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("shared/renders does not exist"), "{err}");
    assert!(!dir.path().join("shared").exists());
    // An output "folder" that is a file.
    std::fs::write(&out, "x").unwrap();
    let o = sim_command(&out, FRAMES, &["--no-render"], &[]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a folder"));
}

#[test]
fn a_truncated_frame_and_leftover_temporaries_are_dealt_with_on_resume() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    sim(&whole, &[], &[]);
    let out = dir.path().join("out");
    sim(&out, &[], &[]);

    // Frame 3 cut short inside its pixel data (its header and fingerprint are whole), frame 5
    // empty, and temporaries a hard kill left: of frame 3 (task 1's) and frame 4 (task 2's).
    let bytes = std::fs::read(frame(&out, 3)).unwrap();
    let idat = bytes.windows(4).position(|w| w == b"IDAT").unwrap();
    std::fs::write(frame(&out, 3), &bytes[..idat + 20]).unwrap();
    std::fs::write(frame(&out, 5), b"").unwrap();
    let mine = out.join("frames/frame_0003.png.partial-4242-00000000000000ab");
    let theirs = out.join("frames/frame_0004.png.partial-4243-00000000000000cd");
    std::fs::write(&mine, b"half").unwrap();
    std::fs::write(&theirs, b"half").unwrap();
    std::fs::remove_file(out.join(GIF)).unwrap();

    // Task 1 of 2 renders frames 1, 3 and 5: the two broken ones again, and cleans up its own.
    let log = sim(&out, &["--shard", "1/2"], &[]);
    assert_eq!(counts(&log), (2, 1), "{log}");
    assert!(log.contains("removed 1 unfinished frame file"), "{log}");
    assert!(!mine.exists());
    assert!(theirs.exists(), "a temporary of another task's frame was removed");
    std::fs::remove_file(&theirs).unwrap();
    assert_eq!(all_bytes(&out, FRAMES), all_bytes(&whole, FRAMES));
}

/// Waits until `path` exists (the run is that far), failing if the run ends first.
fn wait_for(path: &Path, child: &mut std::process::Child) {
    let started = Instant::now();
    while !path.exists() {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "{} never appeared",
            path.display()
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was stopped"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn a_task_stopped_by_sigterm_leaves_no_temporary_and_resumes_when_requeued() {
    // Larger frames, so that the signal comes while the task is rendering.
    let frames = 12;
    let extra = ["--shard", "auto", "--size", "48x36", "--spp", "8"];
    let task2 = slurm_task(4);
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    succeed(sim_command(&whole, frames, &extra[2..], &[]).output().unwrap());

    // Task 2 of 4 renders frames 2, 6 and 10; stopped (as on a time limit) after its first.
    let out = dir.path().join("out");
    let mut child = sim_command(&out, frames, &extra, &task2)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&frame(&out, 2), &mut child);
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(partials(&out), Vec::<String>::new());
    let done = (1..=frames).filter(|&k| frame(&out, k).exists()).count() as u64;
    assert!((1..3).contains(&done), "{done} frames after the signal");

    // Re-queued: only the rest of its frames.
    let log = succeed(sim_command(&out, frames, &extra, &task2).output().unwrap());
    assert_eq!(counts(&log), (3 - done, done), "{log}");
    for k in [2, 6, 10] {
        assert_eq!(
            std::fs::read(frame(&out, k)).unwrap(),
            std::fs::read(frame(&whole, k)).unwrap(),
            "frame {k}"
        );
    }
}

#[test]
fn gif_names_missing_frames_and_leaves_out_those_past_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    sim(&whole, &[], &[]);
    let gif = |frames_dir: &Path, out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_icefall"))
            .arg("gif")
            .arg(frames_dir)
            .args(["--fps", "12", "-o"])
            .arg(out)
            .output()
            .unwrap()
    };

    // An earlier run of 8 frames, then the 6-frame animation into the same folder.
    let out = dir.path().join("out");
    succeed(sim_command(&out, 8, &[], &[]).output().unwrap());
    sim(&out, &[], &[]);
    let joined = dir.path().join("joined.gif");
    let o = gif(&out.join("frames"), &joined);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    succeed(o);
    assert!(
        err.contains("2 frame(s)") && err.contains("past the animation's 6 frames"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&joined).unwrap(),
        std::fs::read(whole.join(GIF)).unwrap()
    );

    // Tasks that did not run: every missing frame is named.
    std::fs::remove_file(frame(&out, 2)).unwrap();
    std::fs::remove_file(frame(&out, 5)).unwrap();
    let o = gif(&out.join("frames"), &dir.path().join("none.gif"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("2 of the animation's 6 frames are missing: frame_0002.png, frame_0005.png"),
        "{err}"
    );
    assert!(!dir.path().join("none.gif").exists());
}
