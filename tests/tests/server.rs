//! End-to-end tests of `babble serve`: the real binary on a free loopback
//! port, driven over HTTP and its WebSocket stream as a script or the
//! dashboard would. Each test starts its own server in its own folder.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use babble_tests::*;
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
    // Just over the 64 KiB limit: a much larger body can break the pipe while
    // it is still being written, after the server answered 413 and closed.
    let huge = format!(r#"{{"goals": [{}]}}"#, vec!["[30, 10]"; 8_000].join(","));
    assert!(huge.len() > 64 * 1024 && huge.len() < 80 * 1024);
    s.refused("POST", &format!("{p}/goals"), &huge, 413, None);
    s.refused("POST", &format!("{p}/goals"), "this is not JSON", 400, None);
    s.refused("POST", "/api/experiments", r#"{"preset": "arm7-sagg-riac"}"#, 429, Some("experiments"));
    // With room again, creation errors name their field.
    s.send("POST", &format!("{p}/pause"), json!(null));
    let s2 = Server::start(&tmp.join("runs2"), &["--no-default"]);
    s2.refused("POST", "/api/experiments", r#"{"preset": "no-such-preset"}"#, 422, Some("preset"));
    s2.refused("POST", "/api/experiments", r#"{"preset": "../../etc"}"#, 422, Some("preset"));
    s2.refused(
        "POST",
        "/api/experiments",
        r#"{"preset": "arm7-sagg-riac", "overrides": {"modes": {"p1": 0.9}}}"#,
        422,
        Some("overrides.modes"),
    );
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
        ("/api/experiments/{id}/events", "get"),
        ("/api/experiments/{id}/stream", "get"),
        ("/api/experiments/{id}/files/{name}", "get"),
    ] {
        assert!(paths.get(path).and_then(|p| p.get(method)).is_some(), "{method} {path} is not documented");
    }
    let schemas = doc["components"]["schemas"].as_object().unwrap();
    assert!(schemas.contains_key("CreateRequest") && schemas.contains_key("ErrorBody"));
    let page = ureq::get(&format!("{}/", s.url)).call().unwrap().into_string().unwrap();
    assert!(page.contains("<canvas id=\"goal-space\""));
    let js = ureq::get(&format!("{}/app.js", s.url)).call().unwrap();
    assert_eq!(js.content_type(), "text/javascript");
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
    let s = Server::start(
        &tmp.join("runs"),
        &["--no-default", "--rerun-web", "--rerun-port", &grpc.to_string(), "--rerun-web-port", &web.to_string()],
    );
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
