//! Server overhead, measured on the real binary:
//!
//! 1. steps/s of a 15-DOF SAGG-RIAC run headless (`babble run`), hosted by
//!    `babble serve` with no viewer, and with 20 viewers on its stream;
//! 2. time from a pause request to the experiment standing still;
//! 3. peak memory of the server process over a 1 000 000-step run;
//! 4. at 200 000 and 2 000 000 steps (`--quick`: 200 000 only): pause
//!    latency there, the snapshot's size, and how long a resume after a
//!    restart takes from it, against replaying the run from its start;
//! 5. time from SIGTERM to the server's exit, at full speed.
//!
//! `cargo bench --workspace --bench server` (add `-- --quick` for a
//! smaller run; BABBLE_BENCH_STEPS and BABBLE_BENCH_MEMORY_STEPS override the
//! budgets, BABBLE_BENCH_EVALUATE_EVERY the resume's evaluation cadence,
//! 20 000 steps by default (0: at the start only; the run then reaches
//! 2 000 000 steps in minutes rather than half an hour); `-- resume` or `-- sigterm` run one part only; `--no-replay`
//! skips the replay from the start, which takes half an hour at 2 000 000
//! steps). Run it on an otherwise idle machine: it times wall clocks.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

#[path = "../tests/common/mod.rs"]
mod common;

use common::{TempDir, assets, babble_bin};
use serde_json::{Value, json};

struct Server {
    child: Child,
    url: String,
}

impl Server {
    fn start(dir: &std::path::Path) -> Self {
        let mut child = Command::new(babble_bin())
            .args(["serve", "--port", "0", "--no-default", "--runs"])
            .arg(dir)
            .env("BABBLE_ASSETS", assets())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn babble serve");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let url = line.split_whitespace().find(|w| w.starts_with("http://")).unwrap().trim_end_matches('/').to_owned();
        Server { child, url }
    }

    fn call(&self, method: &str, path: &str, body: Value) -> Value {
        let r = ureq::request(method, &format!("{}{path}", self.url))
            .timeout(Duration::from_secs(120))
            .set("content-type", "application/json")
            .send_string(&body.to_string())
            .unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        r.into_json().unwrap()
    }

    fn get(&self, path: &str) -> Value {
        ureq::get(&format!("{}{path}", self.url)).call().unwrap().into_json().unwrap()
    }

    /// Peak and current resident memory of the server process, in MiB.
    fn memory(&self) -> (f64, f64) {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id())).unwrap_or_default();
        let field = |name: &str| {
            status
                .lines()
                .find(|l| l.starts_with(name))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
                .map_or(f64::NAN, |kb| kb / 1024.0)
        };
        (field("VmHWM:"), field("VmRSS:"))
    }
}

impl Server {
    /// Creates a 15-DOF SAGG-RIAC experiment (seed 1) of `steps`, evaluated
    /// every `every` steps; returns its id.
    fn create(&self, steps: u64, every: u64, paused: bool) -> String {
        let body = json!({"preset": "arm15-sagg-riac", "seed": 1, "paused": paused,
                          "overrides": {"steps": steps, "evaluation": {"every": every}}});
        self.call("POST", "/api/experiments", body)["id"].as_str().unwrap().to_owned()
    }

    /// The milliseconds a pause request takes to answer, checking that the
    /// experiment then stands still.
    fn pause(&self, id: &str) -> f64 {
        let t0 = Instant::now();
        let landed = self.call("POST", &format!("/api/experiments/{id}/pause"), json!(null));
        let ms = t0.elapsed().as_secs_f64() * 1000.0;
        let step = landed["step"].as_u64().unwrap();
        std::thread::sleep(Duration::from_millis(100));
        let now = self.get(&format!("/api/experiments/{id}"))["step"].as_u64().unwrap();
        assert_eq!(now, step, "the experiment moved after its pause landed");
        ms
    }

    /// Pauses and resumes `cycles` times at moments spread over the run, so
    /// that some land in evaluations; the pause latencies in milliseconds.
    fn pauses(&self, id: &str, cycles: usize) -> Vec<f64> {
        (0..cycles)
            .map(|i| {
                std::thread::sleep(Duration::from_millis(150 + (i as u64 * 97) % 400));
                let ms = self.pause(id);
                self.call("POST", &format!("/api/experiments/{id}/resume"), json!(null));
                ms
            })
            .collect()
    }

    /// Polls the experiment until `ok`; returns it.
    fn wait(&self, id: &str, ok: impl Fn(&Value) -> bool) -> Value {
        loop {
            let e = self.get(&format!("/api/experiments/{id}"));
            if ok(&e) {
                return e;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// SIGTERM, then the seconds until the process is gone.
    fn terminate(mut self) -> f64 {
        let t0 = Instant::now();
        let _ = Command::new("kill").arg("-TERM").arg(self.child.id().to_string()).status();
        let _ = self.child.wait();
        t0.elapsed().as_secs_f64()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Seconds a hosted run of `steps` takes with `viewers` reading its stream.
fn hosted(steps: u64, viewers: usize) -> (f64, u64) {
    let tmp = TempDir::new("bench-serve");
    let s = Server::start(&tmp.join("runs"));
    // One evaluation at the start and one at the end: the bench times learning.
    let id = s.create(steps, steps, true);
    let stop = Arc::new(AtomicBool::new(false));
    let received = Arc::new(AtomicU64::new(0));
    let ws = s.url.replacen("http://", "ws://", 1) + &format!("/api/experiments/{id}/stream");
    let readers: Vec<_> = (0..viewers)
        .map(|_| {
            let (ws, stop, received) = (ws.clone(), Arc::clone(&stop), Arc::clone(&received));
            std::thread::spawn(move || {
                let (mut socket, _) = tungstenite::connect(ws.as_str()).expect("connect");
                while !stop.load(Ordering::Relaxed) {
                    match socket.read() {
                        Ok(tungstenite::Message::Text(t)) => {
                            received.fetch_add(t.len() as u64, Ordering::Relaxed);
                        }
                        Ok(_) => {}
                        Err(_) => break,
                    }
                }
            })
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let t0 = Instant::now();
    s.call("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    s.wait(&id, |e| e["status"] == "finished");
    let secs = t0.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    drop(s);
    for r in readers {
        let _ = r.join();
    }
    (secs, received.load(Ordering::Relaxed))
}

fn headless(steps: u64) -> f64 {
    let tmp = TempDir::new("bench-headless");
    let out = tmp.join("run");
    let t0 = Instant::now();
    let status = Command::new(babble_bin())
        .args(["run", "--preset", "arm15-sagg-riac", "--seed", "1", "--quiet", "--steps", &steps.to_string()])
        .args(["--set", &format!("evaluation.every={steps}"), "--out"])
        .arg(&out)
        .env("BABBLE_ASSETS", assets())
        .status()
        .unwrap();
    assert!(status.success());
    t0.elapsed().as_secs_f64()
}

fn pause_latency(cycles: usize) -> Vec<f64> {
    let tmp = TempDir::new("bench-pause");
    let s = Server::start(&tmp.join("runs"));
    let id = s.create(5_000_000, 20_000, false);
    s.pauses(&id, cycles)
}

fn memory_run(steps: u64) -> (f64, f64, f64) {
    let tmp = TempDir::new("bench-memory");
    let s = Server::start(&tmp.join("runs"));
    let idle = s.memory().1;
    let id = s.create(steps, 250_000, false);
    let t0 = Instant::now();
    let mut last = Instant::now();
    loop {
        let e = s.get(&format!("/api/experiments/{id}"));
        if e["status"] == "finished" {
            break;
        }
        if last.elapsed() > Duration::from_secs(15) {
            eprintln!("  … step {} of {steps} ({:.0} s)", e["step"], t0.elapsed().as_secs_f64());
            last = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let (peak, rss) = s.memory();
    (idle, peak, rss)
}

/// What [`resume`] measures.
struct Resume {
    /// Pause latencies (ms) once the run has `steps` samples.
    pauses: Vec<f64>,
    snapshot_mib: f64,
    from_snapshot_s: f64,
    from_start_s: f64,
}

/// A 15-DOF SAGG-RIAC run, evaluated every `every` steps, taken to `steps`
/// at full speed, paused and resumed a few times there, paused, and the
/// server stopped; then resumed by a new server from its snapshot, and (with
/// `replay`) again with the snapshot removed: a replay from the start.
fn resume(steps: u64, every: u64, replay: bool) -> Resume {
    let tmp = TempDir::new("bench-resume");
    let runs = tmp.join("runs");
    let s = Server::start(&runs);
    let id = s.create(2 * steps, every, false);
    s.wait(&id, |e| e["step"].as_u64().unwrap() >= steps);
    let pauses = s.pauses(&id, 10);
    s.pause(&id);
    s.terminate();
    let dir = runs.join(&id);
    let mib = std::fs::metadata(dir.join("snapshot.bin")).map_or(f64::NAN, |m| m.len() as f64 / (1 << 20) as f64);
    let timed = || {
        let s = Server::start(&runs);
        let t0 = Instant::now();
        s.call("POST", &format!("/api/experiments/{id}/resume"), json!(null));
        s.wait(&id, |e| e["status"] == "running");
        let secs = t0.elapsed().as_secs_f64();
        s.call("POST", &format!("/api/experiments/{id}/pause"), json!(null));
        secs
    };
    let from_snapshot_s = timed();
    std::fs::remove_file(dir.join("snapshot.bin")).unwrap();
    let from_start_s = if replay { timed() } else { f64::NAN };
    Resume { pauses, snapshot_mib: mib, from_snapshot_s, from_start_s }
}

/// Seconds from SIGTERM to exit for a server running a 15-DOF run at full
/// speed, `at` steps in (so late evaluations are under way at times).
fn sigterm(at: u64) -> f64 {
    let tmp = TempDir::new("bench-sigterm");
    let s = Server::start(&tmp.join("runs"));
    let id = s.create(10 * at, 20_000, false);
    s.wait(&id, |e| e["step"].as_u64().unwrap() >= at);
    s.terminate()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let replay = !std::env::args().any(|a| a == "--no-replay");
    let env = |k: &str, d: u64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let steps = env("BABBLE_BENCH_STEPS", if quick { 20_000 } else { 100_000 });
    let memory_steps = env("BABBLE_BENCH_MEMORY_STEPS", if quick { 100_000 } else { 1_000_000 });
    let only = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    if only.as_deref().is_none_or(|o| o == "resume") {
        let sizes: &[u64] = if quick { &[200_000] } else { &[200_000, 2_000_000] };
        for &n in sizes {
            let mut r = resume(n, env("BABBLE_BENCH_EVALUATE_EVERY", 20_000), replay);
            let max = r.pauses.iter().copied().fold(0.0, f64::max);
            println!(
                "at {n} steps: pause median {:.1} ms, max {max:.1} ms over {}; snapshot {:.1} MiB; resume from it {:.2} s, replayed from the start {}",
                median(&mut r.pauses),
                r.pauses.len(),
                r.snapshot_mib,
                r.from_snapshot_s,
                if r.from_start_s.is_nan() { "not measured".to_owned() } else { format!("{:.2} s", r.from_start_s) }
            );
        }
    }
    if only.as_deref().is_none_or(|o| o == "sigterm") {
        let mut t: Vec<f64> = (0..3).map(|i| sigterm(60_000 + 50_000 * i)).collect();
        let max = t.iter().copied().fold(0.0, f64::max);
        println!("SIGTERM → exit at full speed: median {:.2} s, max {max:.2} s over {} runs", median(&mut t), t.len());
    }
    if only.is_some() {
        return;
    }
    println!("babble server bench: arm15-sagg-riac, {steps} steps per timing, 3 repeats (median)");

    let mut h: Vec<f64> = (0..3).map(|_| headless(steps)).collect();
    let h = median(&mut h);
    println!("headless `babble run`      {:>8.2} s  {:>8.0} steps/s", h, steps as f64 / h);
    let mut results = Vec::new();
    for viewers in [0, 20] {
        let mut runs: Vec<(f64, u64)> = (0..3).map(|_| hosted(steps, viewers)).collect();
        runs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (t, bytes) = runs[1];
        results.push(t);
        println!(
            "served, {viewers:>2} stream viewers {:>8.2} s  {:>8.0} steps/s  {:>5.1} % of headless  ({:.1} MiB streamed)",
            t,
            steps as f64 / t,
            100.0 * h / t,
            bytes as f64 / (1 << 20) as f64
        );
    }

    let mut lat = pause_latency(if quick { 8 } else { 20 });
    let max = lat.iter().copied().fold(0.0, f64::max);
    println!("pause request → standing still: median {:.1} ms, max {:.1} ms over {} pauses", median(&mut lat), max, lat.len());

    let (idle, peak, rss) = memory_run(memory_steps);
    println!("memory, {memory_steps}-step run in the server: idle {idle:.0} MiB, peak {peak:.0} MiB, at the end {rss:.0} MiB");
}
