//! End-to-end tests of `babble serve`: the real binary on a free loopback
//! port, driven over HTTP and its WebSocket stream as a script or the
//! dashboard would. Each test starts its own server in its own folder.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::*;
use serde_json::{Value, json};

/// A running `babble serve`, killed when dropped.
struct Server {
    child: Child,
    url: String,
    runs: PathBuf,
}

impl Server {
    fn start(runs: &Path, extra: &[&str]) -> Self {
        let mut cmd = Command::new(babble_bin());
        cmd.args(["serve", "--port", "0", "--runs"]).arg(runs).args(extra);
        cmd.env("BABBLE_ASSETS", assets()).stdout(Stdio::piped()).stderr(Stdio::inherit());
        let mut child = cmd.spawn().expect("spawn babble serve");
        let stdout = child.stdout.take().expect("piped stdout");
        let mut line = String::new();
        BufReader::new(stdout).read_line(&mut line).expect("read the URL line");
        let url = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("no URL in {line:?}"))
            .split('?')
            .next()
            .unwrap()
            .trim_end_matches('/')
            .to_owned();
        Server { child, url, runs: runs.to_path_buf() }
    }

    /// Stops the server as Ctrl-C would (SIGTERM: it checkpoints and leaves).
    fn terminate(mut self) {
        let _ = Command::new("kill").arg("-TERM").arg(self.child.id().to_string()).status();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(30) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("the server did not stop within 30 s of SIGTERM");
    }

    /// Kills the server without warning, as a crash would.
    fn crash(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    fn call(&self, method: &str, path: &str, body: Option<&str>, token: Option<&str>) -> (u16, Value) {
        let mut req = ureq::request(method, &format!("{}{path}", self.url)).timeout(Duration::from_secs(90));
        if let Some(t) = token {
            req = req.set("authorization", &format!("Bearer {t}"));
        }
        let res = match body {
            Some(b) => req.set("content-type", "application/json").send_string(b),
            None => req.call(),
        };
        let res = match res {
            Ok(r) => r,
            Err(ureq::Error::Status(_, r)) => r,
            Err(e) => panic!("{method} {path}: {e}"),
        };
        let status = res.status();
        let text = res.into_string().expect("response body");
        let value = if text.is_empty() { Value::Null } else { serde_json::from_str(&text).unwrap_or(Value::String(text)) };
        (status, value)
    }

    fn get(&self, path: &str) -> Value {
        let (status, v) = self.call("GET", path, None, None);
        assert_eq!(status, 200, "GET {path}: {v}");
        v
    }

    /// A request that must succeed; returns the JSON answer.
    fn send(&self, method: &str, path: &str, body: Value) -> Value {
        let (status, v) = self.call(method, path, Some(&body.to_string()), None);
        assert!((200..300).contains(&status), "{method} {path} {body}: {status} {v}");
        v
    }

    /// A request that must be refused with `status` and a JSON error naming `field`.
    fn refused(&self, method: &str, path: &str, body: &str, status: u16, field: Option<&str>) -> String {
        let (got, v) = self.call(method, path, Some(body), None);
        assert_eq!(got, status, "{method} {path} {body}: expected {status}, got {got} {v}");
        let error = v["error"].as_str().unwrap_or_else(|| panic!("no JSON error in {v}")).to_owned();
        if let Some(f) = field {
            assert_eq!(v["field"], f, "{method} {path} {body}: {v}");
        }
        error
    }

    fn create(&self, preset: &str, seed: u64, overrides: Value, speed: Option<f64>, paused: bool) -> String {
        let body = json!({"preset": preset, "seed": seed, "overrides": overrides, "speed": speed, "paused": paused});
        let v = self.send("POST", "/api/experiments", body);
        v["id"].as_str().expect("an id").to_owned()
    }

    fn experiment(&self, id: &str) -> Value {
        self.get(&format!("/api/experiments/{id}"))
    }

    fn wait_for(&self, id: &str, what: &str, ok: impl Fn(&Value) -> bool) -> Value {
        let t0 = Instant::now();
        loop {
            let e = self.experiment(id);
            if ok(&e) {
                return e;
            }
            assert!(t0.elapsed() < Duration::from_secs(120), "timed out waiting for {what}: {e}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn folder(&self, id: &str) -> PathBuf {
        self.runs.join(id)
    }

    /// Waits until the experiment's `goals.csv` holds at least `bytes`.
    fn wait_for_goals(&self, id: &str, bytes: u64) {
        let goals = self.folder(id).join("goals.csv");
        let t0 = Instant::now();
        while std::fs::metadata(&goals).map_or(0, |m| m.len()) < bytes {
            assert!(t0.elapsed() < Duration::from_secs(120), "goals.csv stayed under {bytes} bytes");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The arm7 preset with a budget long enough that tests end it themselves.
fn long() -> Value {
    json!({"steps": 2_000_000, "evaluation": {"every": 1_000_000}})
}

/// Rows of goals.csv for goals (not sub-goals) after step `after`: (mode, goal_0, goal_1).
fn goals_after(dir: &Path, after: u64) -> Vec<(String, f64, f64)> {
    let (header, rows) = read_csv(&dir.join("goals.csv"));
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let (step, sub, mode, g0, g1) = (col("step"), col("subgoal"), col("mode"), col("goal_0"), col("goal_1"));
    rows.iter()
        .filter(|r| r[sub].is_empty() && r[step].parse::<u64>().unwrap() > after)
        .map(|r| (r[mode].clone(), r[g0].parse().unwrap(), r[g1].parse().unwrap()))
        .collect()
}

#[test]
fn create_pause_step_and_retune_with_statistically_checked_modes() {
    let tmp = TempDir::new("server-retune");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    assert_eq!(s.get("/api/health")["status"], "ok");
    assert!(s.get("/api/presets").as_array().unwrap().iter().any(|p| p["name"] == "arm7-sagg-riac"));
    let id = s.create("arm7-sagg-riac", 3, long(), None, false);
    s.wait_for(&id, "learning under way", |e| e["rounds"].as_u64().unwrap() > 60);

    let paused = s.send("POST", &format!("/api/experiments/{id}/pause"), json!(null));
    assert_eq!(paused["status"], "paused");
    let at = s.experiment(&id)["step"].as_u64().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(s.experiment(&id)["step"].as_u64().unwrap(), at, "a paused experiment does not move");

    // The chapter's 0.7/0.2/0.1 before; mostly mode 2 (uniform in S') after.
    let before = goals_after(&s.folder(&id), 0);
    let r = s.send("PATCH", &format!("/api/experiments/{id}/params"), json!({"p1": 0.05, "p2": 0.9, "p3": 0.05}));
    assert_eq!(r["modes"]["p2"], 0.9);
    let landed = r["landed"][0]["step"].as_u64().unwrap();
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 200}));
    let e = s.wait_for(&id, "200 rounds then a pause", |e| e["status"] == "paused" && e["stepping"].is_null());
    assert_eq!(e["rounds"].as_u64().unwrap(), paused["round"].as_u64().unwrap() + 200);
    let after = goals_after(&s.folder(&id), landed);
    assert_eq!(after.len(), 200, "one goal per round");
    let share = |g: &[(String, f64, f64)], m: &str| g.iter().filter(|x| x.0 == m).count() as f64 / g.len() as f64;
    // Binomial with n = 200: p = 0.9 gives 0.9 ± 0.021; 0.2 would be far off.
    let random = share(&after, "random");
    assert!((0.83..=0.97).contains(&random), "mode-2 share after retune {random:.3}");
    assert!(share(&after, "interest") < 0.12 && share(&after, "lowest-competence") < 0.12);
    let before_random = share(&before, "random");
    assert!(before_random < 0.45, "mode-2 share before retune {before_random:.3} (p2 = 0.2)");

    let log = s.get(&format!("/api/experiments/{id}/events"));
    let actions: Vec<&str> = log.as_array().unwrap().iter().map(|x| x["action"].as_str().unwrap()).collect();
    assert_eq!(actions, ["pause", "modes", "step"]);
    assert_eq!(log[1]["step"].as_u64(), Some(landed));
}

/// Reads stream messages until `done` says so (or 60 s pass).
fn read_stream(url: &str, id: &str, mut done: impl FnMut(&Value) -> bool) -> Vec<Value> {
    let ws = url.replacen("http://", "ws://", 1) + &format!("/api/experiments/{id}/stream");
    let (mut socket, _) = tungstenite::connect(ws.as_str()).expect("connect the stream");
    let t0 = Instant::now();
    let mut got = Vec::new();
    while t0.elapsed() < Duration::from_secs(60) {
        let msg = socket.read().expect("read the stream");
        if let tungstenite::Message::Text(t) = msg {
            let v: Value = serde_json::from_str(t.as_str()).expect("stream messages are JSON");
            let stop = done(&v);
            got.push(v);
            if stop {
                return got;
            }
        }
    }
    panic!("the stream never showed what was waited for; {} messages", got.len());
}

#[test]
fn an_injected_goal_is_attempted_next_and_shows_in_the_stream_and_the_log() {
    let tmp = TempDir::new("server-inject");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 1, long(), None, true);
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 20}));
    s.wait_for(&id, "20 rounds", |e| e["status"] == "paused" && e["rounds"] == 20);
    let given = s.send("POST", &format!("/api/experiments/{id}/goals"), json!({"goals": [[30.5, 10.25], [12.0, -20.0]]}));
    assert_eq!(given["accepted"], 2);
    assert_eq!(given["round"], 20);

    // The stream: a snapshot first, then the two social goals in order.
    let mut social = Vec::new();
    let messages = read_stream(&s.url, &id, |m| {
        for e in m["events"].as_array().unwrap() {
            if e["type"] == "attempt-finished" && e["subgoal"].is_null() && e["mode"] == "social" {
                social.push(e["goal"].clone());
            }
        }
        if m["type"] == "snapshot" {
            s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 3}));
        }
        social.len() >= 2
    });
    assert_eq!(messages[0]["type"], "snapshot");
    assert_eq!(messages[0]["experiment"]["id"], id.as_str());
    assert_eq!(social, vec![json!([30.5, 10.25]), json!([12.0, -20.0])]);
    let all: Vec<&Value> = messages.iter().flat_map(|m| m["events"].as_array().unwrap()).collect();
    assert!(all.iter().any(|e| e["type"] == "intervention" && e["action"] == "goals"), "the intervention is streamed");
    assert!(all.iter().any(|e| e["type"] == "goal-chosen" && e["mode"] == "social"));

    // goals.csv: rounds 21 and 22 are the two social goals, round 23 the learner's own.
    s.wait_for(&id, "the 3 rounds", |e| e["status"] == "paused" && e["rounds"] == 23);
    let rows = goals_after(&s.folder(&id), 0);
    assert_eq!(rows.len(), 23);
    assert_eq!((rows[20].0.as_str(), rows[20].1, rows[20].2), ("social", 30.5, 10.25));
    assert_eq!((rows[21].0.as_str(), rows[21].1, rows[21].2), ("social", 12.0, -20.0));
    assert_ne!(rows[22].0, "social");
    let log = s.get(&format!("/api/experiments/{id}/events"));
    let entry = log.as_array().unwrap().iter().find(|x| x["action"] == "goals").expect("logged");
    assert_eq!(entry["round"], 20);
    assert_eq!(entry["goals"], json!([[30.5, 10.25], [12.0, -20.0]]));
}

#[test]
fn bad_input_is_answered_with_4xx_naming_the_field_and_the_run_goes_on() {
    let tmp = TempDir::new("server-bad-input");
    let s = Server::start(&tmp.join("runs"), &["--no-default", "--max-experiments", "1"]);
    let id = s.create("arm7-sagg-riac", 1, long(), Some(20_000.0), false);
    s.wait_for(&id, "a few rounds", |e| e["rounds"].as_u64().unwrap() > 3);
    let p = format!("/api/experiments/{id}");

    s.refused("POST", &format!("{p}/goals"), r#"{"goals": [[NaN, 0]]}"#, 400, None);
    s.refused("POST", &format!("{p}/goals"), r#"{"goals": [[30, "NaN"]]}"#, 422, Some("goals[0][1]"));
    let e = s.refused("POST", &format!("{p}/goals"), r#"{"goals": [[30, 10], [151, 0]]}"#, 422, Some("goals[1]"));
    assert!(e.contains("outside"), "{e}");
    s.refused("POST", &format!("{p}/goals"), r#"{"goals": [[30]]}"#, 422, Some("goals[0]"));
    s.refused("POST", &format!("{p}/goals"), r#"{"goals": []}"#, 422, Some("goals"));
    // A posture outside the joint limits [−π, π].
    let e = s.refused("POST", &format!("{p}/demonstrations"), r#"{"commands": [[0, 0, 0, 0, 0, 0, 3.5]]}"#, 422, Some("commands[0]"));
    assert!(e.contains("outside the command space"), "{e}");
    let e = s.refused("PATCH", &format!("{p}/params"), r#"{"p1": 0.5, "p2": 0.4, "p3": 0.3}"#, 422, Some("p1+p2+p3"));
    assert!(e.contains("1.2"), "{e}");
    s.refused("PATCH", &format!("{p}/params"), r#"{"p1": 0.5, "p2": 0.5}"#, 422, Some("p3"));
    s.refused("PATCH", &format!("{p}/params"), r#"{"p1": -0.5, "p2": 1.0, "p3": 0.5}"#, 422, Some("p1"));
    s.refused("PATCH", &format!("{p}/params"), r#"{"zeta": 1}"#, 422, Some("zeta"));
    s.refused("PATCH", &format!("{p}/params"), r#"{"mean_weight": -1}"#, 422, Some("mean_weight"));
    let e = s.refused("PATCH", &format!("{p}/params"), r#"{"candidate_cuts": 5000}"#, 422, Some("candidate_cuts"));
    assert!(e.contains("at most 1000"), "{e}");
    s.refused("PATCH", &format!("{p}/params"), r#"{"p4": 1}"#, 422, None);
    s.refused("PATCH", &format!("{p}/params"), r#"{"p1": 0.5,"#, 400, None);
    s.refused("POST", &format!("{p}/speed"), r#"{"steps_per_s": -3}"#, 422, Some("steps_per_s"));
    s.refused("POST", &format!("{p}/step"), r#"{"rounds": 0}"#, 422, Some("rounds"));
    s.refused("POST", "/api/experiments/nope/pause", "", 404, None);
    s.refused("POST", "/api/experiments/nope/goals", r#"{"goals": [[30, 10]]}"#, 404, None);
    // Over the 64 KiB limit, and well over it: the server reads a body of up
    // to 1 MiB to its end before it answers 413, so the answer arrives (a
    // larger one can break the pipe while it is still being written).
    for copies in [8_000, 100_000] {
        let huge = format!(r#"{{"goals": [{}]}}"#, vec!["[30, 10]"; copies].join(","));
        assert!(huge.len() > 64 * 1024 && huge.len() < 1024 * 1024);
        let e = s.refused("POST", &format!("{p}/goals"), &huge, 413, None);
        assert!(e.contains("65536 bytes"), "{e}");
    }
    s.refused("POST", &format!("{p}/goals"), "this is not JSON", 400, None);
    s.refused("POST", "/api/experiments", r#"{"preset": "arm7-sagg-riac"}"#, 429, Some("experiments"));
    // With room again, creation errors name their field.
    s.send("POST", &format!("{p}/pause"), json!(null));
    let s2 = Server::start(&tmp.join("runs2"), &["--no-default"]);
    s2.refused("POST", "/api/experiments", r#"{"preset": "no-such-preset"}"#, 422, Some("preset"));
    s2.refused("POST", "/api/experiments", r#"{"preset": "../../etc"}"#, 422, Some("preset"));
    s2.refused("POST", "/api/experiments", r#"{"preset": "arm7-sagg-riac", "overrides": {"modes": {"p1": 0.9}}}"#, 422, Some("overrides.modes"));
    s2.refused("POST", "/api/experiments", r#"{"preset": "arm7-sagg-riac", "overrides": {"arm.dofs": 0}}"#, 422, Some("overrides.arm.dofs"));
    s2.refused("POST", "/api/experiments", r#"{"preset": "arm7-sagg-riac", "seed": -1}"#, 422, Some("seed"));

    // A client that drops the stream mid-way, and one that never reads.
    let ws = s.url.replacen("http://", "ws://", 1) + &format!("{p}/stream");
    let (mut a, _) = tungstenite::connect(ws.as_str()).unwrap();
    let _ = a.read().unwrap();
    drop(a);
    let (_silent, _) = tungstenite::connect(ws.as_str()).unwrap();

    // The run is unharmed: it resumes and goes on, and its log holds only the pause.
    let before = s.experiment(&id)["step"].as_u64().unwrap();
    s.send("POST", &format!("{p}/resume"), json!(null));
    s.wait_for(&id, "progress after the bad requests", |e| e["status"] == "running" && e["step"].as_u64().unwrap() > before);
    let log = s.get(&format!("{p}/events"));
    let actions: Vec<&str> = log.as_array().unwrap().iter().map(|x| x["action"].as_str().unwrap()).collect();
    assert_eq!(actions, ["pause", "resume"]);
}

/// An answer reaches the client whole even when the route had no use for
/// the request's body. Left unread, a body that came after the request's
/// head made the server close with bytes pending, and the kernel's reset
/// cut a large download short.
#[test]
fn a_download_asked_for_with_a_body_arrives_whole() {
    use std::io::{Read, Write};
    let tmp = TempDir::new("server-unread-body");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 1, long(), None, false);
    // Larger than the sockets' buffers, so the reset lands mid-download.
    s.wait_for_goals(&id, 2_000_000);
    s.send("POST", &format!("/api/experiments/{id}/pause"), json!(null));
    let addr = s.url.trim_start_matches("http://");
    for _ in 0..3 {
        let mut tcp = std::net::TcpStream::connect(addr).unwrap();
        tcp.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        let head = format!("GET /api/experiments/{id}/files/goals.csv HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: 20\r\n\r\n");
        tcp.write_all(head.as_bytes()).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        tcp.write_all(&[b'x'; 20]).unwrap();
        let mut answer = Vec::new();
        tcp.read_to_end(&mut answer).expect("the whole answer, not a reset");
        let split = answer.windows(4).position(|w| w == b"\r\n\r\n").expect("an answer's head") + 4;
        let head = String::from_utf8_lossy(&answer[..split]).to_ascii_lowercase();
        let length: usize = head.lines().find_map(|l| l.strip_prefix("content-length: ")).expect("a length").trim().parse().unwrap();
        assert!(head.starts_with("http/1.1 200"), "{head}");
        assert_eq!(answer.len() - split, length, "the download was cut short");
    }
}

#[test]
fn the_run_folder_downloads_as_one_zip_whose_files_parse_while_the_run_writes_them() {
    use std::io::Read;
    let tmp = TempDir::new("server-archive");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 1, long(), None, false);
    s.wait_for_goals(&id, 300_000);
    // Asked for while the run writes, twice, so that a file growing under
    // the reader is met at least once.
    for _ in 0..2 {
        let answer = ureq::get(&format!("{}/api/experiments/{id}/archive", s.url)).call().unwrap();
        assert_eq!(answer.content_type(), "application/zip");
        assert_eq!(answer.header("content-disposition"), Some(format!("attachment; filename=\"{id}.zip\"").as_str()));
        let mut bytes = Vec::new();
        answer.into_reader().read_to_end(&mut bytes).unwrap();
        let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).expect("a whole zip archive");
        let names: BTreeSet<String> = zip.file_names().map(str::to_owned).collect();
        for f in ["config.toml", "goals.csv", "evaluation.csv", "interventions.jsonl", "recording.rrd"] {
            assert!(names.contains(&format!("{id}/{f}")), "{f} missing from {names:?}");
        }
        assert!(!names.iter().any(|n| n.ends_with("snapshot.bin")), "{names:?}");
        let mut csv = String::new();
        zip.by_name(&format!("{id}/goals.csv")).unwrap().read_to_string(&mut csv).unwrap();
        assert!(csv.len() >= 300_000 && csv.ends_with('\n'), "{} bytes", csv.len());
        let mut rows = ::csv::Reader::from_reader(csv.as_bytes());
        let width = rows.headers().unwrap().len();
        assert!(rows.records().all(|r| r.unwrap().len() == width), "every row whole");
        let mut config = String::new();
        zip.by_name(&format!("{id}/config.toml")).unwrap().read_to_string(&mut config).unwrap();
        assert_eq!(config, read_str(&s.folder(&id).join("config.toml")));
    }
    let (status, v) = s.call("GET", "/api/experiments/nope/archive", None, None);
    assert_eq!(status, 404, "{v}");
}

#[test]
fn a_capped_run_never_shows_a_rate_above_its_cap_even_after_its_evaluations() {
    let tmp = TempDir::new("server-pace");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    // An evaluation every 4000 steps that takes seconds (test goals a young
    // learner cannot reach, each sub-goal tried for up to 300 planning steps): time
    // not spent stepping, which the pace once made up as a burst.
    let cap = 2000.0;
    let id = s.create("arm15-sagg-riac", 1, json!({"steps": 2_000_000, "evaluation": {"every": 4000, "timeout": 300}}), Some(cap), false);
    let (t0, mut evaluations, mut fastest) = (Instant::now(), 0, 0.0f64);
    while t0.elapsed() < Duration::from_secs(20) {
        let e = s.experiment(&id);
        evaluations += usize::from(!e["evaluating"].is_null());
        fastest = fastest.max(e["steps_per_s"].as_f64().unwrap());
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(evaluations > 0, "no evaluation seen under way");
    // One goal's round is up to 250 steps, so a half-second window can read a little over the cap.
    assert!(fastest <= 1.3 * cap, "{fastest} steps/s shown under a cap of {cap}");
    assert!(fastest >= 0.5 * cap, "{fastest} steps/s: the run hardly moved");
}

#[test]
fn a_token_guards_changes_when_set() {
    let tmp = TempDir::new("server-token");
    let s = Server::start(&tmp.join("runs"), &["--no-default", "--token", "s3cret"]);
    let body = r#"{"preset": "arm7-sagg-riac", "paused": true}"#;
    let (status, v) = s.call("POST", "/api/experiments", Some(body), None);
    assert_eq!((status, v["field"].as_str()), (401, Some("authorization")));
    let (status, _) = s.call("POST", "/api/experiments", Some(body), Some("wrong"));
    assert_eq!(status, 401);
    let (status, v) = s.call("POST", "/api/experiments", Some(body), Some("s3cret"));
    assert_eq!(status, 201, "{v}");
    assert_eq!(s.get("/api/experiments").as_array().unwrap().len(), 1, "reading needs no token");
}

#[test]
fn after_a_crash_the_server_lists_earlier_runs_resumes_one_and_replay_reproduces_it() {
    let tmp = TempDir::new("server-restart");
    let runs = tmp.join("runs");
    let s = Server::start(&runs, &["--no-default"]);
    // One that finishes before the crash, and one that is steered, then interrupted.
    let done = s.create("arm7-sagg-riac", 5, json!({"steps": 3000, "evaluation.every": 1000}), None, false);
    let id = s.create("arm7-sagg-riac", 2, json!({"steps": 40_000, "evaluation.every": 10_000}), None, true);
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 15}));
    s.wait_for(&id, "15 rounds", |e| e["status"] == "paused" && e["rounds"] == 15);
    s.send("POST", &format!("/api/experiments/{id}/goals"), json!({"goals": [[20, 20]]}));
    s.send("PATCH", &format!("/api/experiments/{id}/params"), json!({"p1": 0.5, "p2": 0.3, "p3": 0.2, "g_max": 30, "mean_weight": 1.5}));
    s.send("POST", &format!("/api/experiments/{id}/speed"), json!({"steps_per_s": 8000}));
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    s.wait_for(&done, "the short run to finish", |e| e["status"] == "finished");
    let summary = read(&runs.join(&done).join("summary.json"));
    s.wait_for(&id, "a checkpoint past step 8000", |_| {
        std::fs::read(runs.join(&id).join("checkpoint.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<Value>(&b).ok())
            .is_some_and(|c| c["step"].as_u64().unwrap() > 8000)
    });
    s.crash();

    let s = Server::start(&runs, &["--no-default"]);
    let list = s.get("/api/experiments");
    let status = |i: &str| list.as_array().unwrap().iter().find(|e| e["id"] == i).map(|e| e["status"].clone());
    assert_eq!(status(&done), Some(json!("finished")));
    assert_eq!(status(&id), Some(json!("interrupted")));
    assert_eq!(read(&runs.join(&done).join("summary.json")), summary, "a finished run is untouched");
    // …and the dashboard draws it from its files: its goals, splits and curve.
    let snapshot = read_stream(&s.url, &done, |m| m["type"] == "snapshot").pop().unwrap();
    let events = snapshot["events"].as_array().unwrap();
    let count = |t: &str| events.iter().filter(|e| e["type"] == t).count();
    assert_eq!(count("attempt-finished"), goals_after(&runs.join(&done), 0).len());
    let attempts = || events.iter().filter(|e| e["type"] == "attempt-finished");
    assert!(attempts().all(|e| e["interest"].is_f64()), "each goal carries its region's interest, which the interest curves draw");
    assert!(attempts().any(|e| e["interest"].as_f64() > Some(0.0)));
    assert_eq!(count("evaluation"), read_csv(&runs.join(&done).join("evaluation.csv")).1.len());
    let regions = read_json(&runs.join(&done).join("regions.json"));
    let splits = regions["regions"].as_array().unwrap().iter().filter(|r| !r["split_at"].is_null()).count();
    assert_eq!(count("region-split"), splits);
    assert_eq!(snapshot["leaves"].as_array().unwrap().len(), splits + 1, "a binary tree has one more leaf than splits");
    let r = s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    assert_eq!(r["status"], "resuming");
    let e = s.wait_for(&id, "the resumed run to finish", |e| e["status"] == "finished");
    assert_eq!(e["step"].as_u64(), Some(40_000));
    assert_eq!(e["modes"]["p1"], 0.5, "the retune survived the crash");
    let log = s.get(&format!("/api/experiments/{id}/events"));
    let actions: Vec<&str> = log.as_array().unwrap().iter().map(|x| x["action"].as_str().unwrap()).collect();
    assert_eq!(actions, ["step", "goals", "modes", "regions", "speed", "resume"]);
    s.terminate();

    // config + seed + log → the same folder, byte for byte.
    let replay = tmp.join("replay");
    ok(&tmp.0, &["replay", runs.join(&id).to_str().unwrap(), "--out", replay.to_str().unwrap()]);
    for f in RUN_FILES.iter().chain(&["interventions.jsonl"]) {
        assert!(read(&runs.join(&id).join(f)) == read(&replay.join(f)), "{f} differs between the resumed run and its replay");
    }
    let rows = goals_after(&replay, 0);
    assert_eq!(rows[15].0, "social", "the injected goal is the 16th");
}

/// Rows per entity path in a recording, read back with Rerun's own decoder.
fn recording_rows(path: &Path) -> std::collections::BTreeMap<String, usize> {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut rows = std::collections::BTreeMap::new();
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        if let rerun::log::LogMsg::ArrowMsg(_, arrow) = msg.expect("a well-formed recording") {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("a chunk");
            *rows.entry(chunk.entity_path().to_string()).or_default() += chunk.num_rows();
        }
    }
    rows
}

#[test]
fn each_experiment_records_what_it_did_to_a_rerun_file() {
    let tmp = TempDir::new("server-rerun");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    // 12 000 steps: enough for this seed to split at least twice (8 000 split once
    // after the neighbour search became approximate).
    let id = s.create("arm7-sagg-riac", 4, json!({"steps": 12000, "evaluation.every": 2000}), None, true);
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 5}));
    s.wait_for(&id, "5 rounds", |e| e["status"] == "paused" && e["rounds"] == 5);
    s.send("POST", &format!("/api/experiments/{id}/goals"), json!({"goals": [[25, 5]]}));
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    let e = s.wait_for(&id, "the run to finish", |e| e["status"] == "finished");
    let dir = s.folder(&id);
    let rows = recording_rows(&dir.join("recording.rrd"));

    let regions = read_json(&dir.join("regions.json"));
    let splits = regions["regions"].as_array().unwrap().iter().filter(|r| !r["split_at"].is_null()).count();
    assert!(splits >= 2, "a run that splits: {splits}");
    let goals = goals_after(&dir, 0);
    let own = goals.iter().filter(|g| g.0 != "social").count();
    let (_, evals) = read_csv(&dir.join("evaluation.csv"));
    let log = s.get(&format!("/api/experiments/{id}/events"));
    let expect = [
        ("/goal_space/regions", 1 + splits),
        ("/goal_space/goals", own),
        ("/goal_space/social", 1),
        ("/arm/pose", e["rounds"].as_u64().unwrap() as usize),
        ("/curves/test_error", evals.len()),
        ("/curves/competence", goals.len()),
        ("/interventions", log.as_array().unwrap().len()),
    ];
    for (entity, n) in expect {
        assert_eq!(rows.get(entity).copied(), Some(n), "{entity} in {rows:?}");
    }
    for entity in ["/goal_space/bounds", "/goal_space/reachable", "/curves/interest", "/description"] {
        assert!(rows.contains_key(entity), "{entity} in {rows:?}");
    }
}

#[test]
fn the_openapi_document_lists_every_route_and_the_dashboard_is_served() {
    let tmp = TempDir::new("server-openapi");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let doc = s.get("/api/openapi.json");
    assert!(doc["openapi"].as_str().unwrap().starts_with("3."), "{}", doc["openapi"]);
    let paths = doc["paths"].as_object().unwrap();
    for (path, method) in [
        ("/api/health", "get"),
        ("/api/presets", "get"),
        ("/api/experiments", "get"),
        ("/api/experiments", "post"),
        ("/api/experiments/{id}", "get"),
        ("/api/experiments/{id}", "delete"),
        ("/api/experiments/{id}/pause", "post"),
        ("/api/experiments/{id}/resume", "post"),
        ("/api/experiments/{id}/stop", "post"),
        ("/api/experiments/{id}/step", "post"),
        ("/api/experiments/{id}/speed", "post"),
        ("/api/experiments/{id}/params", "patch"),
        ("/api/experiments/{id}/goals", "post"),
        ("/api/experiments/{id}/islands/{island}", "delete"),
        ("/api/experiments/{id}/demonstrations", "post"),
        ("/api/experiments/{id}/events", "get"),
        ("/api/experiments/{id}/stream", "get"),
        ("/api/experiments/{id}/files/{name}", "get"),
        ("/api/experiments/{id}/archive", "get"),
    ] {
        assert!(paths.get(path).and_then(|p| p.get(method)).is_some(), "{method} {path} is not documented");
    }
    let schemas = doc["components"]["schemas"].as_object().unwrap();
    assert!(schemas.contains_key("CreateRequest") && schemas.contains_key("ErrorBody"));
    let page = ureq::get(&format!("{}/", s.url)).call().unwrap().into_string().unwrap();
    assert!(page.contains("<canvas id=\"goal-space\""));
    // Every file the page loads, each as what it is (a module served as
    // anything but JavaScript is refused by the browser).
    const MODULES: [&str; 11] =
        ["/app.js", "/page.js", "/controls.js", "/space.js", "/body.js", "/curves.js", "/api.js", "/state.js", "/plane.js", "/chart.js", "/series.js"];
    let modules: Vec<String> = MODULES.iter().map(|m| ureq::get(&format!("{}{m}", s.url)).call().unwrap().into_string().unwrap()).collect();
    // Loaded by the page itself, or imported by one of its modules.
    let loaded = |path: &str| page.contains(&format!("\"{path}\"")) || modules.iter().any(|m| m.contains(&format!("\".{path}\"")));
    let scripts = MODULES.iter().chain(&["/vendor/uplot/uPlot.iife.min.js"]).map(|&m| (m, "text/javascript"));
    for (path, kind) in scripts.chain([("/style.css", "text/css"), ("/vendor/uplot/uPlot.min.css", "text/css"), ("/favicon.ico", "image/svg+xml")]) {
        let r = ureq::get(&format!("{}{path}", s.url)).call().unwrap();
        assert_eq!(r.content_type(), kind, "{path}");
        assert!(path == "/favicon.ico" || loaded(path), "{path} is loaded by the page");
    }
    let (status, v) = s.call("GET", "/api/nope", None, None);
    assert_eq!(status, 404, "{v}");
    assert!(v["error"].is_string());
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

#[test]
fn rerun_web_serves_the_viewer_and_the_grpc_stream_on_loopback() {
    let tmp = TempDir::new("server-rerun-web");
    let (grpc, web) = (free_port(), free_port());
    let s = Server::start(&tmp.join("runs"), &["--no-default", "--rerun-web", "--rerun-port", &grpc.to_string(), "--rerun-web-port", &web.to_string()]);
    let health = s.get("/api/health");
    assert_eq!(health["rerun_proxy"], format!("rerun+http://127.0.0.1:{grpc}/proxy"));
    let viewer = health["rerun_viewer"].as_str().expect("a viewer URL").to_owned();
    assert!(viewer.starts_with(&format!("http://127.0.0.1:{web}")), "{viewer}");
    assert!(viewer.contains(&format!("url=rerun%2Bhttp%3A%2F%2F127%2E0%2E0%2E1%3A{grpc}%2Fproxy")), "{viewer}");
    let page = ureq::get(&viewer).call().expect("the web viewer answers").into_string().unwrap();
    assert!(page.to_lowercase().contains("<html") && page.contains(".wasm") || page.contains("rerun"), "{page:.300}");
    std::net::TcpStream::connect(("127.0.0.1", grpc)).expect("the gRPC proxy listens");
    // An experiment streams to it (and still writes its file).
    let id = s.create("arm7-sagg-riac", 1, json!({"steps": 2000, "evaluation.every": 1000}), None, false);
    s.wait_for(&id, "the run to finish", |e| e["status"] == "finished");
    assert!(recording_rows(&s.folder(&id).join("recording.rrd")).contains_key("/goal_space/goals"));
}

/// The quadruped through the same API: 3-D goals, its gait on request, and a
/// recording with the 3-D goals and the gait's boxes.
#[test]
fn a_quadruped_experiment_shows_its_gait_and_records_it() {
    let tmp = TempDir::new("server-quadruped");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("quadruped-sagg-riac", 2, json!({"steps": 40, "evaluation.every": 20}), None, true);
    let info = s.experiment(&id);
    assert_eq!(info["goal_axes"], json!(["u", "v", "θ"]));
    assert_eq!((info["body"].as_str(), info["dofs"].as_u64(), &info["reach"]), (Some("quadruped"), Some(12), &Value::Null));
    let gait_path = format!("/api/experiments/{id}/gait");
    assert_eq!(s.call("GET", &gait_path, None, None).0, 404, "nothing ran yet: no gait");
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 5}));
    s.wait_for(&id, "5 rounds", |e| e["status"] == "paused" && e["rounds"] == 5);
    let gait = s.get(&gait_path);
    let parts = gait["parts"].as_array().unwrap();
    assert_eq!(parts.len(), 14, "trunk, head and 3 links per leg");
    let frames = gait["frames"].as_array().unwrap();
    assert!(frames.len() > 10 && frames.iter().all(|f| f["poses"].as_array().unwrap().len() == 14), "{}", frames.len());
    s.refused("POST", &format!("/api/experiments/{id}/goals"), r#"{"goals": [[2.0, 0.5]]}"#, 422, Some("goals[0]"));
    s.send("POST", &format!("/api/experiments/{id}/goals"), json!({"goals": [[2.0, 0.5, 0.1]]}));
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    let e = s.wait_for(&id, "the run to finish", |e| e["status"] == "finished");
    assert_eq!(s.call("GET", &gait_path, None, None).0, 409, "a finished experiment's gait is in its recording");
    let dir = s.folder(&id);
    let rows = recording_rows(&dir.join("recording.rrd"));
    let goals = goals_after(&dir, 0);
    let own = goals.iter().filter(|g| g.0 != "social").count();
    assert_eq!(rows.get("/goal_space/goals_3d").copied(), Some(goals.len()), "{rows:?}");
    assert_eq!(rows.get("/goal_space/goals").copied(), Some(own), "{rows:?}");
    assert_eq!(rows.get("/body/pose").copied(), Some(e["rounds"].as_u64().unwrap() as usize), "{rows:?}");
    let boxes = rows.get("/body/parts").copied().unwrap_or(0);
    assert!(boxes >= frames.len() && boxes % frames.len() == 0, "whole gaits of {} frames: {boxes} rows", frames.len());
    assert!(!rows.contains_key("/arm/pose") && !rows.contains_key("/goal_space/reachable"), "{rows:?}");
}

/// Demonstrations to the arm: postures given as commands or as points the
/// teacher solves, refused with the field to blame when bad, recorded in
/// demonstrations.csv and Rerun, and replayed byte for byte.
#[test]
fn an_arm_experiment_is_shown_how_and_replays_it() {
    let tmp = TempDir::new("server-demonstrations");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 3, json!({"steps": 4000, "evaluation.every": 2000}), None, true);
    let p = format!("/api/experiments/{id}/demonstrations");
    let r = s.send("POST", &p, json!({"at": [[30.0, 10.0]]}));
    assert_eq!((r["accepted"].as_u64(), r["commands"][0].as_array().map(Vec::len)), (Some(1), Some(7)), "{r}");
    s.send("POST", &p, json!({"commands": [[0.1, 0.2, 0.3, 0.0, -0.2, 0.1, 0.0]]}));
    // Bad ones change nothing and name the field.
    let e = s.refused("POST", &p, r#"{"commands": [[0.1, 0.2]]}"#, 422, Some("commands[0]"));
    assert!(e.contains("command space has 7"), "{e}");
    s.refused("POST", &p, r#"{"commands": [[0, 0, 0, 9, 0, 0, 0]]}"#, 422, Some("commands[0]"));
    s.refused("POST", &p, r#"{"commands": [[0, 0, 0, NaN, 0, 0, 0]]}"#, 400, None);
    s.refused("POST", &p, r#"{"commands": [[0, 0, 0, 1e400, 0, 0, 0]]}"#, 400, None);
    let e = s.refused("POST", &p, r#"{"at": [[49.0, 40.0]]}"#, 422, Some("at[0]"));
    assert!(e.contains("no posture"), "{e}");
    s.refused("POST", &p, r#"{"at": [[30.0]]}"#, 422, Some("at[0]"));
    s.refused("POST", &p, r#"{"at": [[30, 10]], "commands": [[0, 0, 0, 0, 0, 0, 0]]}"#, 422, Some("commands"));
    s.refused("POST", &p, r#"{}"#, 422, Some("commands"));
    s.refused("POST", &p, r#"{"commands": []}"#, 422, Some("commands"));
    s.refused("POST", "/api/experiments/nobody/demonstrations", r#"{"at": [[30, 10]]}"#, 404, None);
    let log = s.get(&format!("/api/experiments/{id}/events"));
    assert_eq!(log.as_array().unwrap().iter().filter(|x| x["action"] == "demonstrations").count(), 2, "{log}");
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!({}));
    s.wait_for(&id, "the end", |e| e["status"] == "finished");
    let dir = s.folder(&id);
    let (header, rows) = read_csv(&dir.join("demonstrations.csv"));
    assert_eq!(header[..4], ["step", "by", "repetitions", "command_0"], "{header:?}");
    assert_eq!(rows.len(), 2, "{rows:?}");
    let reached: Vec<f64> = ["reached_0", "reached_1"].iter().map(|c| rows[0][header.iter().position(|h| h == c).unwrap()].parse().unwrap()).collect();
    assert!((reached[0] - 30.0).hypot(reached[1] - 10.0) < 1e-6, "the arm got where the teacher aimed: {reached:?}");
    assert_eq!((rows[0][1].as_str(), rows[0][2].as_str()), ("person", "5"));
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary["demonstrations"].as_u64(), Some(2), "{summary}");
    assert!(summary["demonstration_steps"].as_u64() > Some(12), "{summary}");
    let rows = recording_rows(&dir.join("recording.rrd"));
    assert_eq!((rows.get("/goal_space/demonstrations").copied(), rows.get("/arm/demonstration").copied()), (Some(2), Some(2)), "{rows:?}");
    ok(&tmp.0, &["replay", dir.to_str().unwrap(), "--out", tmp.join("replay").to_str().unwrap()]);
    assert_same_run_files(&dir, &tmp.join("replay"), "the replay of a demonstrated run differs");
    // The quadruped's teacher gives the synergy of its library whose outcome
    // is nearest the point, and the quadruped does what the library says.
    let q = s.create("quadruped-sagg-riac", 1, json!({"steps": 8}), None, true);
    let r = s.send("POST", &format!("/api/experiments/{q}/demonstrations"), json!({"at": [[2.0, 1.0, 0.0]]}));
    let synergy: Vec<f64> = serde_json::from_value(r["commands"][0].clone()).unwrap();
    let library: babble_engine::social::teacher::SynergyLibrary = toml::from_str(&read_str(&assets().join("teachers/quadruped.toml"))).unwrap();
    let space = babble_engine::body::quadruped::QuadrupedConfig::default().goal_space;
    let (best, _) = library.best(&[2.0, 1.0, 0.0], &space).unwrap();
    assert_eq!(synergy, library.synergy(best));
    s.send("POST", &format!("/api/experiments/{q}/resume"), json!({}));
    s.wait_for(&q, "the quadruped's end", |e| e["status"] == "finished");
    let (header, rows) = read_csv(&s.folder(&q).join("demonstrations.csv"));
    let at = |c: &str| rows[0][header.iter().position(|h| h == c).unwrap()].parse::<f64>().unwrap();
    let reached = [at("reached_0"), at("reached_1"), at("reached_2")];
    assert!(reached.iter().zip(library.outcomes[best]).all(|(a, b)| (a - b).abs() < 1e-6), "{reached:?} against {:?}", library.outcomes[best]);
    // Another quadruped than the library's, and a body with no teacher.
    let other = s.create("quadruped-sagg-riac", 1, json!({"steps": 8, "quadruped.friction": 0.5}), None, true);
    let e = s.refused("POST", &format!("/api/experiments/{other}/demonstrations"), r#"{"at": [[1, 2, 0]]}"#, 422, Some("at"));
    assert!(e.contains("another quadruped"), "{e}");
    let p = s.create("playground-iac", 1, json!({"steps": 8}), None, true);
    let e = s.refused("POST", &format!("/api/experiments/{p}/demonstrations"), r#"{"at": [[0, 1, 0, 0.5]]}"#, 422, Some("at"));
    assert!(e.contains("give commands"), "{e}");
    // After a restart the dashboard draws the demonstrations from the folder,
    // the arm's postures (base and 7 joints) included.
    drop(s);
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let snapshot = read_stream(&s.url, &id, |v| v["type"] == "snapshot").pop().unwrap();
    let demos: Vec<&Value> = snapshot["events"].as_array().unwrap().iter().filter(|e| e["type"] == "demonstration").collect();
    assert_eq!(demos.len(), 2, "{snapshot}");
    assert_eq!((demos[0]["posture"].as_array().map(Vec::len), demos[0]["by"].as_str()), (Some(8), Some("person")), "{}", demos[0]);
    let hand = demos[0]["posture"][7].as_array().unwrap();
    assert!((hand[0].as_f64().unwrap() - 30.0).hypot(hand[1].as_f64().unwrap() - 10.0) < 1e-6, "the posture's hand is the teacher's point: {hand:?}");
}

/// An island of exploration: opened by a social goal, listed with the
/// experiment, drawing goals marked "island" in goals.csv, removed on
/// request, refused with the field or a 404 when bad, in summary.json and
/// Rerun, and replayed byte for byte.
#[test]
fn an_island_is_opened_listed_removed_and_replayed() {
    let tmp = TempDir::new("server-islands");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 2, json!({"steps": 12000, "evaluation.every": 6000}), None, true);
    s.send("POST", &format!("/api/experiments/{id}/goals"), json!({"goals": [[40.0, -20.0]], "island": true}));
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 15}));
    let e = s.wait_for(&id, "the island", |e| e["status"] == "paused" && e["islands"].as_array().is_some_and(|i| i.len() == 1));
    let island = &e["islands"][0];
    assert_eq!((island["id"].as_u64(), island["center"].clone()), (Some(0), json!([40.0, -20.0])), "{e}");
    assert!(island["radius"].as_f64().unwrap() >= 15.0 && island["share"].as_f64().unwrap() > 0.0, "{island}");
    let p = format!("/api/experiments/{id}/islands");
    s.refused("DELETE", &format!("{p}/7"), "", 404, None);
    s.refused("DELETE", &format!("{p}/x"), "", 404, None);
    s.refused("DELETE", "/api/experiments/nobody/islands/0", "", 404, None);
    s.refused("POST", &format!("/api/experiments/{id}/goals"), r#"{"goals": [[400, 0]], "island": true}"#, 422, Some("goals[0]"));
    s.refused("POST", &format!("/api/experiments/{id}/goals"), r#"{"goals": [[40, 0]], "island": 3}"#, 422, None);
    let many = json!({"goals": vec![[30.0, 5.0]; 64], "island": true}).to_string();
    let e = s.refused("POST", &format!("/api/experiments/{id}/goals"), &many, 422, Some("island"));
    assert!(e.contains("limit of 64"), "{e}");
    let r = s.send("DELETE", &format!("{p}/0"), json!(null));
    assert!(r["round"].is_u64(), "{r}");
    let log = s.get(&format!("/api/experiments/{id}/events"));
    let actions: Vec<&str> = log.as_array().unwrap().iter().filter_map(|x| x["action"].as_str()).collect();
    assert!(actions.contains(&"goals") && actions.contains(&"remove-island"), "{log}");
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!({}));
    s.wait_for(&id, "the end", |e| e["status"] == "finished");
    let dir = s.folder(&id);
    let island_goals = goals_after(&dir, 0).iter().filter(|g| g.0 == "island").count() as u64;
    assert!(island_goals > 0, "goals drawn in the island");
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary["island_goals"].as_u64(), Some(island_goals), "{summary}");
    let record = &summary["islands"][0];
    assert_eq!(record["center"], json!([40.0, -20.0]), "{summary}");
    assert!(record["removed_at"].as_u64() >= record["opened_at"].as_u64(), "{summary}");
    let rows = recording_rows(&dir.join("recording.rrd"));
    assert!(rows.get("/goal_space/islands").copied().unwrap_or(0) >= 2, "opened, grown, closed: {rows:?}");
    ok(&tmp.0, &["replay", dir.to_str().unwrap(), "--out", tmp.join("replay").to_str().unwrap()]);
    assert_same_run_files(&dir, &tmp.join("replay"), "the replay of a run with an island differs");
    // A strategy without goals of its own opens none.
    let a = s.create("arm7-actuator-random", 1, json!({"steps": 20}), None, true);
    let e = s.refused("POST", &format!("/api/experiments/{a}/goals"), r#"{"goals": [[30, 0]], "island": true}"#, 422, Some("island"));
    assert!(e.contains("opens no islands"), "{e}");
    s.refused("DELETE", &format!("/api/experiments/{a}/islands/0"), "", 422, Some("island"));
}

// ---------------------------------------------------------------------------
// Reliability: each defect found by a hostile test, as a test
// ---------------------------------------------------------------------------

#[test]
fn huge_numbers_are_refused_naming_the_bound_and_the_experiment_goes_on() {
    let tmp = TempDir::new("server-huge");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 1, long(), Some(20_000.0), false);
    let p = format!("/api/experiments/{id}");
    s.wait_for(&id, "a few rounds", |e| e["rounds"].as_u64().unwrap() > 3);
    for zeta in ["35184372088832", "2305843009213693952"] {
        let e = s.refused("PATCH", &format!("{p}/params"), &format!(r#"{{"zeta": {zeta}}}"#), 422, Some("zeta"));
        assert!(e.contains("at most"), "{e}");
    }
    s.refused("PATCH", &format!("{p}/params"), r#"{"g_max": 18446744073709551615}"#, 422, Some("g_max"));
    for speed in ["1e-300", "1e300", "0"] {
        let e = s.refused("POST", &format!("{p}/speed"), &format!(r#"{{"steps_per_s": {speed}}}"#), 422, Some("steps_per_s"));
        assert!(e.contains("[0.1, 1000000000]"), "{e}");
    }
    s.refused("POST", "/api/experiments", r#"{"preset": "arm7-sagg-riac", "overrides": {"steps": 1e12}}"#, 422, None);
    s.refused("POST", "/api/experiments", r#"{"preset": "arm7-sagg-riac", "speed": 1e-300}"#, 422, Some("speed"));
    let before = s.experiment(&id)["step"].as_u64().unwrap();
    s.wait_for(&id, "more steps", |e| e["status"] == "running" && e["step"].as_u64().unwrap() > before);
}

#[test]
fn test_goals_are_named_sets_of_the_assets_only() {
    let tmp = TempDir::new("server-test-goals");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let field = Some("overrides.evaluation.test_goals");
    let mut answers = Vec::new();
    for path in ["/dev/zero", "../presets/arm7-sagg-riac.toml", "/etc/passwd", "../../Cargo.toml", "nope.csv", "/nonexistent"] {
        let body = json!({"preset": "arm7-sagg-riac", "overrides": {"evaluation.test_goals": path}}).to_string();
        let e = s.refused("POST", "/api/experiments", &body, 422, field);
        assert!(e.contains("arm-half-disc-100.csv"), "the error lists the known sets: {e}");
        assert!(!e.contains("No such file") && !e.contains("os error"), "the error tells nothing of the disk: {e}");
        answers.push(e.replace(path, "PATH"));
    }
    // A file that exists and one that does not get the same answer.
    assert_eq!(answers[2], answers[5]);
    assert!(s.get("/api/experiments").as_array().unwrap().is_empty(), "no experiment was made");
}

#[test]
fn another_site_cannot_steer_or_watch_the_server() {
    let tmp = TempDir::new("server-cross-site");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 1, long(), None, true);
    let url = format!("{}/api/experiments/{id}/goals", s.url);
    let body = r#"{"goals": [[30, 10]]}"#;
    let status = |r: Result<ureq::Response, ureq::Error>| match r {
        Ok(r) => r.status(),
        Err(ureq::Error::Status(c, _)) => c,
        Err(e) => panic!("{e}"),
    };
    // A form post, and a text/plain fetch: neither needs a preflight.
    assert_eq!(status(ureq::post(&url).set("content-type", "text/plain").send_string(body)), 415);
    assert_eq!(status(ureq::post(&url).set("content-type", "application/x-www-form-urlencoded").send_string(body)), 415);
    let foreign = ureq::post(&url).set("content-type", "application/json").set("origin", "http://evil.example");
    assert_eq!(status(foreign.send_string(body)), 403);
    let other_port = ureq::post(&url).set("content-type", "application/json").set("origin", "http://127.0.0.1:1");
    assert_eq!(status(other_port.send_string(body)), 403);
    // DNS rebinding: a foreign name that resolves to 127.0.0.1.
    assert_eq!(status(ureq::get(&format!("{}/api/experiments", s.url)).set("host", "evil.example").call()), 421);
    let host = s.url.trim_start_matches("http://").to_owned();
    let own = ureq::post(&url).set("content-type", "application/json").set("origin", &format!("http://{host}"));
    assert_eq!(status(own.send_string(body)), 200, "the dashboard's own origin is welcome");
    // The stream refuses a foreign origin.
    let ws = s.url.replacen("http://", "ws://", 1) + &format!("/api/experiments/{id}/stream");
    let mut req = tungstenite::client::IntoClientRequest::into_client_request(ws.as_str()).unwrap();
    req.headers_mut().insert("origin", "http://evil.example".parse().unwrap());
    assert!(tungstenite::connect(req).is_err(), "a foreign origin's WebSocket was accepted");
    let log = s.get(&format!("/api/experiments/{id}/events"));
    assert_eq!(log.as_array().unwrap().len(), 1, "only the same-origin request landed: {log}");
}

#[test]
fn with_a_non_loopback_bind_reading_run_data_needs_the_token() {
    let tmp = TempDir::new("server-bind-all");
    let s = Server::start(&tmp.join("runs"), &["--no-default", "--bind", "0.0.0.0", "--token", "t0k"]);
    assert_eq!(s.call("GET", "/api/health", None, None).0, 200, "health is open");
    let (status, v) = s.call("GET", "/api/experiments", None, None);
    assert_eq!((status, v["field"].as_str()), (401, Some("authorization")));
    assert_eq!(s.call("GET", "/api/experiments", None, Some("t0k")).0, 200);
    assert_eq!(s.call("GET", "/api/experiments?token=t0k", None, None).0, 200, "a link can carry the token");
}

/// The checkpoint of a folder, as JSON.
fn checkpoint(dir: &Path) -> Option<Value> {
    std::fs::read(dir.join("checkpoint.json")).ok().and_then(|b| serde_json::from_slice(&b).ok())
}

#[test]
fn a_creation_killed_at_once_keeps_its_speed_cap_and_its_pause_on_disk() {
    let tmp = TempDir::new("server-created");
    let runs = tmp.join("runs");
    let s = Server::start(&runs, &["--no-default"]);
    let capped = s.create("arm7-sagg-riac", 4, json!({"steps": 30_000}), Some(2500.0), false);
    let paused = s.create("arm7-sagg-riac", 5, json!({"steps": 30_000}), None, true);
    // Killed well before the first periodic checkpoint (every 2 s).
    s.crash();
    let c = checkpoint(&runs.join(&capped)).expect("a checkpoint written with the creation");
    assert_eq!((c["speed"].as_f64(), c["paused"].as_bool()), (Some(2500.0), Some(false)), "{c}");
    assert_eq!(checkpoint(&runs.join(&paused)).expect("a checkpoint")["paused"], true);

    let s = Server::start(&runs, &["--no-default"]);
    assert_eq!(s.experiment(&capped)["speed"], 2500.0, "the speed cap is shown before the resume");
    s.send("POST", &format!("/api/experiments/{capped}/resume"), json!(null));
    let e = s.wait_for(&capped, "the resumed run", |e| e["status"] == "running");
    assert_eq!(e["speed"], 2500.0, "the speed cap is restored");
    let steps = e["step"].as_u64().unwrap();
    std::thread::sleep(Duration::from_secs(2));
    let later = s.experiment(&capped)["step"].as_u64().unwrap();
    assert!(later - steps <= 2 * 2500 + 2000, "{} steps in 2 s under a cap of 2500/s", later - steps);
}

#[test]
fn an_acknowledged_intervention_survives_a_crash_right_after_it_and_so_does_the_speed() {
    let tmp = TempDir::new("server-ack");
    let runs = tmp.join("runs");
    let s = Server::start(&runs, &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 3, json!({"steps": 30_000, "evaluation.every": 10_000}), Some(3000.0), false);
    s.wait_for(&id, "a checkpoint", |_| checkpoint(&runs.join(&id)).is_some());
    // Acknowledged, then killed before the next periodic checkpoint.
    let landed = s.send("POST", &format!("/api/experiments/{id}/goals"), json!({"goals": [[21.5, 3.25]]}));
    s.crash();
    let c = checkpoint(&runs.join(&id)).unwrap();
    assert!(c["round"].as_u64().unwrap() <= landed["round"].as_u64().unwrap(), "{c} vs {landed}");

    let s = Server::start(&runs, &["--no-default"]);
    assert_eq!(s.experiment(&id)["speed"], 3000.0, "the speed cap is shown before the resume");
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    let e = s.wait_for(&id, "the resumed run to pass the goal", |e| e["status"] == "running" && e["rounds"].as_u64() > landed["round"].as_u64());
    assert_eq!(e["speed"], 3000.0, "the speed cap is restored");
    s.send("POST", &format!("/api/experiments/{id}/pause"), json!(null));
    // The pause is answered first, then its snapshot flushes the files.
    s.wait_for(&id, "the pause's checkpoint", |_| checkpoint(&runs.join(&id)).is_some_and(|c| c["paused"] == true));
    let rows = goals_after(&runs.join(&id), 0);
    let round = landed["round"].as_u64().unwrap() as usize;
    assert_eq!((rows[round].0.as_str(), rows[round].1, rows[round].2), ("social", 21.5, 3.25), "the goal is attempted at its round");
    let log = s.get(&format!("/api/experiments/{id}/events"));
    let actions: Vec<&str> = log.as_array().unwrap().iter().map(|x| x["action"].as_str().unwrap()).collect();
    assert_eq!(actions, ["goals", "pause"], "a resume after a restart is not an intervention");
}

#[test]
fn a_crash_during_a_resume_loses_nothing() {
    let tmp = TempDir::new("server-crash-resume");
    let runs = tmp.join("runs");
    let s = Server::start(&runs, &["--no-default"]);
    // Capped, so that checkpoints (every 2 s) fall while it runs on a fast machine too.
    let id = s.create("arm7-sagg-riac", 4, json!({"steps": 60_000, "evaluation.every": 20_000}), Some(6_000.0), true);
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 10}));
    s.wait_for(&id, "10 rounds", |e| e["status"] == "paused" && e["rounds"] == 10);
    s.send("POST", &format!("/api/experiments/{id}/goals"), json!({"goals": [[40, -5]]}));
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    s.wait_for(&id, "a checkpoint past 20 000 steps", |_| checkpoint(&runs.join(&id)).is_some_and(|c| c["step"].as_u64().unwrap() > 20_000));
    s.crash();
    let (log, check) = (read(&runs.join(&id).join("interventions.jsonl")), checkpoint(&runs.join(&id)).unwrap());
    for _ in 0..3 {
        let s = Server::start(&runs, &["--no-default"]);
        s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
        std::thread::sleep(Duration::from_millis(150));
        s.crash();
        let now = read(&runs.join(&id).join("interventions.jsonl"));
        assert!(now.starts_with(&log), "the log was rewritten by a resume");
        let c = checkpoint(&runs.join(&id)).expect("checkpoint.json survives a crash during a resume");
        assert!(c["round"].as_u64() >= check["round"].as_u64(), "{c} went back from {check}");
    }
    let s = Server::start(&runs, &["--no-default"]);
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    let e = s.wait_for(&id, "the run to finish", |e| e["status"] == "finished");
    assert_eq!(e["step"], 60_000);
    s.terminate();
    let replay = tmp.join("replay");
    ok(&tmp.0, &["replay", runs.join(&id).to_str().unwrap(), "--out", replay.to_str().unwrap()]);
    assert_same_run_files(&runs.join(&id), &replay, "the run resumed through crashes differs from its replay");
}

#[test]
fn a_second_server_on_the_same_runs_folder_is_refused_naming_the_first() {
    let tmp = TempDir::new("server-lock");
    let runs = tmp.join("runs");
    let first = Server::start(&runs, &["--no-default"]);
    let out = Command::new(babble_bin()).args(["serve", "--port", "0", "--no-default", "--runs"]).arg(&runs).env("BABBLE_ASSETS", assets()).output().unwrap();
    assert!(!out.status.success(), "a second server started");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("in use") && err.contains(&first.child.id().to_string()), "{err}");
    first.terminate();
    let again = Server::start(&runs, &["--no-default"]);
    assert_eq!(again.get("/api/health")["status"], "ok", "the folder is free once the first is gone");
}

#[test]
fn an_idle_experiment_writes_nothing_and_a_failed_one_can_be_resumed() {
    let tmp = TempDir::new("server-idle-failed");
    let runs = tmp.join("runs");
    let s = Server::start(&runs, &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 2, long(), None, true);
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 5}));
    s.wait_for(&id, "5 rounds", |e| e["status"] == "paused" && e["rounds"] == 5);
    let dir = runs.join(&id);
    let stamp = |f: &str| std::fs::metadata(dir.join(f)).and_then(|m| m.modified()).ok();
    // The pause at the end of the steps is saved just after it is shown.
    s.wait_for(&id, "the pause's checkpoint", |_| checkpoint(&dir).is_some_and(|c| c["round"] == 5));
    std::thread::sleep(Duration::from_millis(300));
    let before = (stamp("checkpoint.json"), stamp("goals.csv"));
    std::thread::sleep(Duration::from_millis(4500));
    assert_eq!((stamp("checkpoint.json"), stamp("goals.csv")), before, "a paused experiment wrote to its folder");
    // Repeated pauses change nothing, so they are not logged either.
    for _ in 0..3 {
        assert_eq!(s.send("POST", &format!("/api/experiments/{id}/pause"), json!(null))["status"], "paused");
    }
    assert!(s.get(&format!("/api/experiments/{id}/events")).as_array().unwrap().iter().all(|x| x["action"] != "pause"));

    // A full disk: the next checkpoint is written into /dev/full, and fails.
    let tmp_checkpoint = dir.join("checkpoint.tmp");
    std::os::unix::fs::symlink("/dev/full", &tmp_checkpoint).unwrap();
    s.send("POST", &format!("/api/experiments/{id}/step"), json!({"rounds": 40}));
    let e = s.wait_for(&id, "the failure", |e| e["status"] == "failed");
    assert!(e["error"].as_str().unwrap().contains("No space left"), "{e}");
    // Once the disk has room again, it resumes from its folder.
    std::fs::remove_file(&tmp_checkpoint).unwrap();
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    s.wait_for(&id, "running again", |e| e["status"] == "running" && e["rounds"].as_u64().unwrap() > 5);
}

#[test]
fn a_restart_goes_on_with_the_default_experiment_instead_of_adding_one() {
    let tmp = TempDir::new("server-default");
    let runs = tmp.join("runs");
    let s = Server::start(&runs, &["--preset", "arm7-sagg-riac"]);
    s.wait_for("arm7-sagg-riac-s1", "a checkpoint", |_| checkpoint(&runs.join("arm7-sagg-riac-s1")).is_some());
    s.terminate();
    let s = Server::start(&runs, &["--preset", "arm7-sagg-riac"]);
    let ids: Vec<String> = s.get("/api/experiments").as_array().unwrap().iter().map(|e| e["id"].as_str().unwrap().to_owned()).collect();
    assert_eq!(ids, ["arm7-sagg-riac-s1"]);
    s.wait_for("arm7-sagg-riac-s1", "it to run again", |e| e["status"] == "running");
}

#[test]
fn a_viewer_that_stops_reading_is_dropped_within_seconds() {
    let tmp = TempDir::new("server-silent");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 1, long(), Some(20_000.0), false);
    let ws = s.url.replacen("http://", "ws://", 1) + &format!("/api/experiments/{id}/stream");
    let (mut silent, _) = tungstenite::connect(ws.as_str()).unwrap();
    std::thread::sleep(Duration::from_secs(13));
    // What it was sent before it was dropped is still buffered; then the stream ends.
    let t0 = Instant::now();
    while silent.read().is_ok() {
        assert!(t0.elapsed() < Duration::from_secs(5), "still connected 13 s after it stopped reading");
    }
}

/// Every intervention in `log` (a JSON array) that matches `acked`
/// (round, action and the rest of the entry).
fn logged(log: &[Value], acked: &Value) -> bool {
    log.iter().any(|x| x == acked)
}

/// Reads `interventions.jsonl` as the server wrote it.
fn log_lines(dir: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(dir.join("interventions.jsonl")).unwrap_or_default();
    text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect()
}

/// kill -9 at moments spread over rounds, evaluations, checkpoints and
/// resumes: every acknowledged intervention is in the log afterwards, and
/// the run, resumed to its end, is its own replay.
#[test]
fn kill_9_at_any_moment_loses_nothing_acknowledged() {
    let tmp = TempDir::new("server-kill-9");
    let runs = tmp.join("runs");
    // A small linear congruential generator: the moments are random but the same on every run of the test.
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move |n: u64| {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (seed >> 33) % n
    };
    let mut acked: Vec<Value> = Vec::new();
    let mut id = String::new();
    let mut had: Option<Value> = None;
    for round in 0..6 {
        let s = Server::start(&runs, &["--no-default"]);
        if round == 0 {
            // Capped, so that the run outlasts the six kills (about 25 s) on a fast machine too.
            id = s.create("arm7-sagg-riac", 6, json!({"steps": 80_000, "evaluation.every": 4_000}), Some(3_000.0), false);
        } else {
            s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
        }
        for _ in 0..1 + next(3) {
            std::thread::sleep(Duration::from_millis(next(900)));
            let (path, body) = match next(4) {
                0 => ("goals", json!({"goals": [[next(50) as f64, next(40) as f64 - 20.0]]})),
                1 => ("params", json!({"p1": 0.6, "p2": 0.3, "p3": 0.1})),
                2 => ("pause", json!(null)),
                _ => ("resume", json!(null)),
            };
            let method = if path == "params" { "PATCH" } else { "POST" };
            let (status, v) = s.call(method, &format!("/api/experiments/{id}/{path}"), Some(&body.to_string()), None);
            if status == 200 && path != "params" {
                // The acknowledged entry, as the log must hold it.
                let log = s.get(&format!("/api/experiments/{id}/events"));
                let last = log.as_array().unwrap().last().cloned();
                if let Some(x) = last.filter(|x| x["round"] == v["round"] && x["action"] == path) {
                    acked.push(x);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(next(1500)));
        s.crash();
        let log = log_lines(&runs.join(&id));
        for a in &acked {
            assert!(logged(&log, a), "acknowledged {a} is not in the log after kill -9 number {}", round + 1);
        }
        let now = checkpoint(&runs.join(&id));
        if let Some(c) = &had {
            let now = now.as_ref().expect("checkpoint.json lost");
            assert!(now["round"].as_u64() >= c["round"].as_u64(), "the checkpoint went back from {c} to {now}");
        }
        had = now.or(had);
    }
    let s = Server::start(&runs, &["--no-default"]);
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    let e = s.wait_for(&id, "a running experiment", |e| e["status"] != "resuming");
    if e["status"] == "paused" {
        s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    }
    s.wait_for(&id, "the run to finish", |e| e["status"] == "finished");
    s.terminate();
    let replay = tmp.join("replay");
    ok(&tmp.0, &["replay", runs.join(&id).to_str().unwrap(), "--out", replay.to_str().unwrap()]);
    assert_same_run_files(&runs.join(&id), &replay, "the run resumed through kill -9s differs from its replay");
}

/// A property-based fuzz of every route, bounded in time: random methods,
/// ids and bodies (well-formed or not, with huge, tiny, negative and
/// non-finite numbers). No answer is a 5xx, the experiment keeps going, and
/// its folder stays readable.
#[test]
fn a_fuzz_of_every_route_gets_no_5xx_and_the_experiment_keeps_going() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestCaseError, TestRunner};

    let tmp = TempDir::new("server-fuzz");
    let runs = tmp.join("runs");
    let s = Server::start(&runs, &["--no-default", "--max-experiments", "3"]);
    let id = s.create("arm7-sagg-riac", 1, long(), Some(5_000.0), false);
    let numbers = prop_oneof![
        Just(json!(0)),
        Just(json!(-1)),
        Just(json!(1)),
        Just(json!(0.5)),
        Just(json!(1e308)),
        Just(json!(-1e308)),
        Just(json!(1e-300)),
        Just(json!(35_184_372_088_832u64)),
        Just(json!(u64::MAX)),
        Just(json!("NaN")),
        Just(json!(null)),
        Just(json!(true)),
        Just(json!("x".repeat(300))),
        (-200.0..200.0f64).prop_map(|v| json!(v)),
    ];
    let fields = prop_oneof![
        Just("p1"),
        Just("p2"),
        Just("p3"),
        Just("g_max"),
        Just("zeta"),
        Just("candidate_cuts"),
        Just("mean_weight"),
        Just("steps_per_s"),
        Just("rounds"),
        Just("goals"),
        Just("island"),
        Just("preset"),
        Just("seed"),
        Just("speed"),
        Just("paused"),
        Just("overrides"),
    ];
    let value = prop_oneof![
        numbers.clone(),
        proptest::collection::vec(proptest::collection::vec(numbers.clone(), 0..4), 0..4).prop_map(|g| json!(g)),
        Just(json!("arm7-sagg-riac")),
        Just(json!("../../etc/passwd")),
        Just(json!({"steps": 2000, "evaluation.test_goals": "/dev/zero"})),
        Just(json!({"regions.zeta": 35_184_372_088_832u64})),
        Just(json!({"arm.dofs": 1_000_000})),
    ];
    let body = prop_oneof![
        proptest::collection::btree_map(fields, value, 0..4).prop_map(|m| serde_json::to_string(&m).unwrap()),
        Just(String::new()),
        Just("{\"p1\": 0.5,".to_owned()),
        "[ -~]{0,40}",
    ];
    let routes = prop_oneof![
        Just(("POST", "pause")),
        Just(("POST", "resume")),
        Just(("POST", "step")),
        Just(("POST", "speed")),
        Just(("PATCH", "params")),
        Just(("POST", "goals")),
        Just(("DELETE", "islands/0")),
        Just(("DELETE", "islands/4294967296")),
        Just(("GET", "events")),
        Just(("GET", "files")),
        Just(("GET", "files/goals.csv")),
        Just(("GET", "files/..%2Fconfig.toml")),
        Just(("GET", "gait")),
        Just(("GET", "")),
        Just(("PUT", "pause")),
        Just(("POST", "experiments")),
        Just(("DELETE", "nope")),
    ];
    let ids = prop_oneof![Just(id.clone()), Just("nope".to_owned()), Just("..".to_owned()), Just("%00".to_owned())];
    let t0 = Instant::now();
    let budget = Duration::from_secs(45);
    let mut runner = TestRunner::new(Config { cases: 2000, failure_persistence: None, ..Config::default() });
    let sent = std::sync::atomic::AtomicU32::new(0);
    let result = runner.run(&(routes, ids, body), |((method, route), target, body)| {
        if t0.elapsed() > budget {
            return Ok(());
        }
        sent.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = match route {
            "experiments" => "/api/experiments".to_owned(),
            "nope" => format!("/api/experiments/{target}-gone"),
            "" => format!("/api/experiments/{target}"),
            r => format!("/api/experiments/{target}/{r}"),
        };
        let (status, v) = s.call(method, &path, (!body.is_empty() || method != "GET").then_some(body.as_str()), None);
        if status >= 500 {
            return Err(TestCaseError::fail(format!("{method} {path} {body:?}: {status} {v}")));
        }
        Ok(())
    });
    result.unwrap();
    let sent = sent.into_inner();
    assert!(sent > 100, "only {sent} requests in the time budget");
    // Whatever the fuzz left it in, the experiment can still be steered and goes on.
    let e = s.experiment(&id);
    assert!(e["status"] == "running" || e["status"] == "paused", "{e}");
    s.send("POST", &format!("/api/experiments/{id}/speed"), json!({"steps_per_s": null}));
    s.send("POST", &format!("/api/experiments/{id}/resume"), json!(null));
    let before = s.experiment(&id)["step"].as_u64().unwrap();
    s.wait_for(&id, "progress after the fuzz", |e| e["step"].as_u64().unwrap() > before);
    let dir = runs.join(&id);
    read_csv(&dir.join("goals.csv"));
    read_csv(&dir.join("evaluation.csv"));
    assert_eq!(log_lines(&dir).len(), read_str(&dir.join("interventions.jsonl")).lines().count(), "every log line is JSON");
}

/// A playground experiment is hosted like the others: paused, stepped,
/// retuned live (IAC's ε and C1, logged and replayable), guided with a
/// sensory goal; its folder gets the behaviour curves and stages when it ends.
#[test]
fn a_playground_experiment_is_steered_and_retuned_live() {
    let tmp = TempDir::new("server-playground");
    let s = Server::start(&tmp.join("runs"), &["--no-default"]);
    let id = s.create("playground-iac", 3, json!({"steps": 3000}), None, true);
    let e = s.experiment(&id);
    assert_eq!((e["body"].as_str(), e["strategy"].as_str(), e["goal_axes"].as_array().map(Vec::len)), (Some("playground"), Some("iac"), Some(4)));
    assert_eq!(e["iac"]["epsilon"], 0.35, "{e}");
    // SM(t), for the dashboard's view of IAC's regions: the motor axes, head pan × head tilt first.
    assert_eq!((e["sensorimotor"]["axes"].as_array().map(Vec::len), &e["sensorimotor"]["view"]), (Some(6), &json!([3, 4])), "{e}");
    let p = format!("/api/experiments/{id}");
    let r = s.send("PATCH", &format!("{p}/params"), json!({"epsilon": 0.1, "c1": 100}));
    assert_eq!((r["iac"]["epsilon"].as_f64(), r["iac"]["c1"].as_u64(), r["iac"]["tau"].as_u64()), (Some(0.1), Some(100), Some(15)), "{r}");
    // Two changes of different fields sent together both hold.
    std::thread::scope(|t| {
        let (s, p) = (&s, &p);
        for change in [json!({"tau": 12}), json!({"split": false}), json!({"theta": 20})] {
            t.spawn(move || s.send("PATCH", &format!("{p}/params"), change));
        }
    });
    let i = &s.experiment(&id)["iac"];
    assert_eq!((i["tau"].as_u64(), i["split"].as_bool(), i["theta"].as_u64(), i["c1"].as_u64()), (Some(12), Some(false), Some(20), Some(100)), "{i}");
    s.send("PATCH", &format!("{p}/params"), json!({"tau": 15, "theta": 25, "split": true}));
    // The same values again change nothing: answered, not logged.
    let r = s.send("PATCH", &format!("{p}/params"), json!({"tau": 15, "theta": 25}));
    assert_eq!(r["landed"], json!([]), "{r}");
    s.refused("PATCH", &format!("{p}/params"), r#"{"epsilon": 1.5}"#, 422, Some("epsilon"));
    s.refused("PATCH", &format!("{p}/params"), r#"{"c1": 1}"#, 422, Some("c1"));
    s.refused("PATCH", &format!("{p}/params"), r#"{"p1": 0.5, "p2": 0.3, "p3": 0.2}"#, 422, Some("p1"));
    s.send("POST", &format!("{p}/goals"), json!({"goals": [[0.0, 1.0, 0.0, 0.5]]}));
    s.refused("POST", &format!("{p}/goals"), r#"{"goals": [[0.0, 1.0, 0.0, 1.5]]}"#, 422, Some("goals[0]"));
    // A demonstration: bite the ear (head turned to it, a crouch within reach).
    s.send("POST", &format!("{p}/demonstrations"), json!({"commands": [[-1.0, 0.0, 0.7, 0.656, -0.643, -1.0]]}));
    let e = s.refused("POST", &format!("{p}/demonstrations"), r#"{"commands": [[0.0, 0.0]]}"#, 422, Some("commands[0]"));
    assert!(e.contains("command space has 6"), "{e}");
    s.refused("POST", &format!("{p}/demonstrations"), r#"{"commands": [[0, 0, 0, 3, 0, 0]]}"#, 422, Some("commands[0]"));
    s.refused("POST", &format!("{p}/demonstrations"), r#"{"commands": []}"#, 422, Some("commands"));
    s.send("POST", &format!("{p}/step"), json!({"rounds": 5}));
    s.wait_for(&id, "five rounds", |e| e["rounds"].as_u64() == Some(5) && e["status"] == "paused");
    s.send("POST", &format!("{p}/resume"), json!({}));
    s.wait_for(&id, "the end", |e| e["status"] == "finished");
    let dir = s.folder(&id);
    let log = read_str(&dir.join("interventions.jsonl"));
    assert!(log.contains(r#""action":"iac""#) && log.contains(r#""epsilon":0.1"#), "{log}");
    // 1 + 3 changes sent together + 1 restoring; the repeat is not among them.
    assert_eq!(log.matches(r#""action":"iac""#).count(), 5, "{log}");
    assert!(log.contains(r#""action":"demonstrations""#), "{log}");
    let (header, rows) = read_csv(&dir.join("experimentations.csv"));
    let mouth = header.iter().position(|h| h == "outcome_2").unwrap();
    assert_eq!((rows[0][3].as_str(), rows[0][mouth].as_str()), ("0.7", "1"), "the demonstration is the first action, and it holds the ear: {:?}", rows[0]);
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary["social_goals"].as_u64(), Some(1), "{summary}");
    assert_eq!(summary["playground"]["actions"].as_u64(), Some(summary["steps"].as_u64().unwrap() - 1), "one step went to the social goal's attempt");
    assert!(dir.join("fig2-behaviour.png").is_file() && dir.join("primitives.csv").is_file());
    // The recording: the mat, a gaze per action, Fig. 2's rows, the stages.
    let rows = recording_rows(&dir.join("recording.rrd"));
    let actions = summary["playground"]["actions"].as_u64().unwrap() as usize;
    let (_, fig2) = read_csv(&dir.join("primitives.csv"));
    let stages = summary["playground"]["stages"].as_array().unwrap().len();
    // IAC's tree in regions.json: SM(t) named, every region with its steps.
    let tree = read_json(&dir.join("regions.json"));
    assert_eq!((tree["tree"].as_str(), tree["c1"].as_u64()), (Some("sensorimotor"), Some(100)), "{}", tree["tree"]);
    let regions = tree["regions"].as_array().unwrap();
    let splits = regions.iter().filter(|r| r["split_at"].is_u64()).count();
    assert!(splits > 0 && regions.len() == 1 + 2 * splits, "{} regions, {splits} splits", regions.len());
    assert_eq!(summary["regions"].as_u64(), Some(regions.len() as u64));
    assert!(regions.iter().skip(1).all(|r| r["created_at"].as_u64() > Some(0) && r["depth"].as_u64() > Some(0)));
    for (entity, n) in [
        ("/playground/objects", 1),
        ("/playground/gaze", actions),
        ("/curves/prediction_error", actions),
        ("/behaviour/primitives/bite", fig2.len()),
        ("/behaviour/looking/adult", fig2.len()),
        ("/sensorimotor/bounds", 1),
        ("/sensorimotor/actions", actions),
        ("/sensorimotor/regions", 1 + splits),
    ] {
        assert_eq!(rows.get(entity).copied(), Some(n), "{entity} in {rows:?}");
    }
    assert_eq!(rows.get("/playground/stages").copied().unwrap_or(0), stages, "{rows:?}");
    // The replay from the log gives the same folder.
    ok(&tmp.0, &["replay", dir.to_str().unwrap(), "--out", tmp.join("replay").to_str().unwrap()]);
    assert_same_run_files(&dir, &tmp.join("replay"), "the replay of a retuned playground run differs");
}

#[test]
fn a_finished_run_is_continued_with_more_steps_and_replays_to_the_same_folder() {
    let tmp = TempDir::new("server-continue");
    let runs = tmp.join("runs");
    let s = Server::start(&runs, &["--no-default"]);
    let id = s.create("arm7-sagg-riac", 3, json!({"steps": 2500, "evaluation.every": 1000}), None, false);
    s.wait_for(&id, "the run to finish", |e| e["status"] == "finished");
    assert!(runs.join(&id).join("snapshot.bin").exists(), "a served run keeps its last snapshot to be continued from");
    let path = format!("/api/experiments/{id}/continue");
    s.refused("POST", &path, r#"{"steps": 0}"#, 422, Some("steps"));
    s.refused("POST", &path, r#"{"steps": 2000000000}"#, 422, Some("steps"));
    s.refused("POST", &path, r#"{"steps": -5}"#, 422, None);
    s.refused("POST", "/api/experiments/nope/continue", r#"{"steps": 5}"#, 404, None);
    let landed = s.send("POST", &path, json!({"steps": 2000}));
    assert_eq!(landed["step"], 2500);
    let e = s.wait_for(&id, "the continued run to finish", |e| e["status"] == "finished" && e["step"] == 4500);
    assert_eq!(e["budget"], 4500);
    let (_, rows) = read_csv(&runs.join(&id).join("evaluation.csv"));
    let steps: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(steps, ["0", "1000", "2000", "2500", "3000", "4000", "4500"], "the old end's evaluation stays, the last moves to the new end");
    assert_eq!(read_json(&runs.join(&id).join("summary.json"))["steps"], 4500);
    let log = s.get(&format!("/api/experiments/{id}/events"));
    assert_eq!(log[0]["action"], "extend");
    assert_eq!((log[0]["steps"].as_u64(), log[0]["step"].as_u64()), (Some(2000), Some(2500)));

    // A live run's budget grows in place; a stopped one is not continued.
    let live = s.create("arm7-sagg-riac", 4, json!({"steps": 40_000, "evaluation.every": 10_000}), None, true);
    s.send("POST", &format!("/api/experiments/{live}/continue"), json!({"steps": 1000}));
    assert_eq!(s.experiment(&live)["budget"], 41_000);
    s.send("POST", &format!("/api/experiments/{live}/stop"), json!(null));
    s.wait_for(&live, "the stop", |e| e["status"] == "stopped");
    s.refused("POST", &format!("/api/experiments/{live}/continue"), r#"{"steps": 1000}"#, 409, None);
    s.terminate();

    // A restart lists the continued run as finished at its new budget.
    let s = Server::start(&runs, &["--no-default"]);
    let e = s.experiment(&id);
    assert_eq!((e["status"].as_str(), e["budget"].as_u64()), (Some("finished"), Some(4500)));
    s.terminate();

    // config + seed + log (with its extension) → the same folder, byte for byte.
    let replay = tmp.join("replay");
    ok(&tmp.0, &["replay", runs.join(&id).to_str().unwrap(), "--out", replay.to_str().unwrap()]);
    for f in RUN_FILES.iter().chain(&["interventions.jsonl"]) {
        assert!(read(&runs.join(&id).join(f)) == read(&replay.join(f)), "{f} differs between the continued run and its replay");
    }
}
