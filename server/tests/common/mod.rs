//! Helpers shared by babble's end-to-end tests and the server bench: the
//! real binary, temporary folders, reading run folders. Each test binary
//! uses part of them.
#![allow(dead_code)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::Value;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// The workspace root (the parent of the `babble` crate).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("server/ has a parent").to_path_buf()
}

pub fn assets() -> PathBuf {
    workspace().join("assets")
}

/// The `babble` binary that Cargo built for these tests, with the features
/// and profile of the test run.
pub fn babble_bin() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_babble"))
}

/// A fresh, empty directory under the system temp dir, removed on drop unless
/// the test failed (then it is kept, and its path printed, for a look).
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(name: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("babble-tests-{}-{n}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }

    pub fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} for inspection", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Runs `babble ARGS` in `cwd` with the workspace's assets.
pub fn babble_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(babble_bin()).args(args).current_dir(cwd).env("BABBLE_ASSETS", assets()).output().expect("spawn babble")
}

pub fn describe(args: &[&str], out: &Output) -> String {
    format!(
        "babble {}\nstatus: {}\n--- stdout\n{}\n--- stderr\n{}",
        args.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Runs babble and asserts success; returns stdout.
pub fn ok(cwd: &Path, args: &[&str]) -> String {
    let out = babble_in(cwd, args);
    assert!(out.status.success(), "expected success:\n{}", describe(args, &out));
    String::from_utf8(out.stdout).expect("utf-8 stdout")
}

/// Runs babble and asserts failure (non-zero exit); returns stderr.
pub fn fails(cwd: &Path, args: &[&str]) -> String {
    let out = babble_in(cwd, args);
    assert!(!out.status.success(), "expected a non-zero exit:\n{}", describe(args, &out));
    assert_ne!(out.status.code(), None, "killed by a signal:\n{}", describe(args, &out));
    String::from_utf8(out.stderr).expect("utf-8 stderr")
}

pub const RUN_FILES: [&str; 7] = ["config.toml", "goals.csv", "evaluation.csv", "evaluation-goals.csv", "demonstrations.csv", "regions.json", "summary.json"];

/// The files of a finished run's folder, whichever driver wrote it: the data
/// files, the intervention log (empty if nobody steered) and the recording.
pub fn folder_files() -> BTreeSet<String> {
    RUN_FILES.iter().chain(&["interventions.jsonl", "recording.rrd"]).map(|s| s.to_string()).collect()
}

pub fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("reading {}: {e}", p.display()))
}

pub fn read_str(p: &Path) -> String {
    String::from_utf8(read(p)).unwrap_or_else(|_| panic!("{} is not UTF-8", p.display()))
}

pub fn read_json(p: &Path) -> Value {
    serde_json::from_str(&read_str(p)).unwrap_or_else(|e| panic!("{} is not JSON: {e}", p.display()))
}

/// A CSV file without quoting (all babble's are numbers and bare words):
/// the header and the rows.
pub fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = read_str(p);
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_else(|| panic!("{} is empty", p.display()));
    let split = |l: &str| l.split(',').map(str::to_owned).collect::<Vec<_>>();
    let header = split(header);
    let rows: Vec<_> = lines.map(split).collect();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "{} row {} has {} fields, header {}", p.display(), i + 1, r.len(), header.len());
    }
    (header, rows)
}

/// Asserts every run-folder file is byte-identical in `a` and `b`; `why` says
/// what a difference would mean.
pub fn assert_same_run_files(a: &Path, b: &Path, why: &str) {
    for f in RUN_FILES {
        assert!(read(&a.join(f)) == read(&b.join(f)), "{f}: {why}");
    }
}

pub fn files_in(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir).unwrap_or_else(|e| panic!("reading {}: {e}", dir.display())).map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect()
}
