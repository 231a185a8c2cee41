//! A session: one run, its intervention log and the sinks its events go to.
//! Every driver — `babble run`, `babble replay`, `babble compare` and the
//! server's experiments — runs through a [`Session`], so the run folder, the
//! Rerun recording and the live view are fed by the same code, and an
//! intervention lands in one place ([`Session::land`]).
//!
//! What a session promises about its folder:
//! - an intervention is appended to `interventions.jsonl` and synced to disk
//!   before [`Session::land`] returns, and the log is never rewritten;
//! - `checkpoint.json` says how far the run had got (round, step, paused,
//!   speed), written atomically and only when it changed;
//! - `snapshot.bin` holds the run's whole state at a recent round (the
//!   engine's [`Run::snapshot`], plus what the folder's writers had counted
//!   and how long their files were), written atomically;
//! - [`Session::resume`] continues an unfinished folder exactly: from its
//!   snapshot (or, without one, from the start), the data files cut back to
//!   what the snapshot saw, it replays the log's later entries up to the
//!   checkpoint (or the last logged intervention, if later). The result is
//!   byte for byte the folder of a run that was never interrupted.

use std::fs::File;
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, bail};
use babble_engine::run::Work;
use babble_engine::{Config, Event, Run};
use serde::{Deserialize, Serialize};

use crate::intervention::{self, Action, End, Intervention, LogWriter};
use crate::recording::{Recorder, RecorderState, Sinks};
use crate::run_folder::{RunFolder, RunWriter, Summary, WriterState, file};

/// Something that sees a session's rounds and interventions besides its
/// folder and recording: the server's live view.
pub trait Sink: Send {
    /// One round's events, with the run as the round left it.
    fn round(&mut self, run: &Run, events: &[Event]);
    /// An intervention, once it is on disk and landed.
    fn intervention(&mut self, _run: &Run, _x: &Intervention) {}
    /// A resume restored the folder to `landed` interventions and the data
    /// files as they are now; the replay's rounds follow.
    fn restored(&mut self, _folder: &RunFolder, _landed: &[Intervention]) {}
}

/// `checkpoint.json`: where an unfinished run had got to.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub round: u64,
    pub step: u64,
    pub paused: bool,
    /// The pace cap in force (steps per second), if any.
    #[serde(default)]
    pub speed: Option<f64>,
}

/// How a session is set up.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The run's name in the recording (the experiment id, the folder's name).
    pub id: String,
    /// Write `recording.rrd` (and stream it to `sinks.connect`); `None`: no recording.
    pub recording: Option<Sinks>,
}

/// Why an intervention was not landed.
#[derive(Debug, thiserror::Error)]
pub enum LandError {
    /// The run cannot take it (a strategy without p1/p2/p3, a goal outside
    /// S′…): nothing was logged or changed.
    #[error("{0}")]
    Refused(String),
    /// It could not be written to the log (a full disk…): nothing was changed.
    #[error("{0:#}")]
    Io(anyhow::Error),
}

pub struct Session {
    run: Run,
    folder: RunFolder,
    log: LogWriter,
    landed: Vec<Intervention>,
    writer: Option<RunWriter>,
    recorder: Option<Recorder>,
    viewers: Vec<Box<dyn Sink>>,
    events: Vec<Event>,
    checkpoint: Option<Checkpoint>,
    /// Round and log length of the last snapshot written or resumed from.
    snapshotted: Option<(u64, u64)>,
    /// Whether [`Self::finish`] leaves the last snapshot in the folder.
    keep_snapshot: bool,
}

/// A session resumed from its folder, and what its checkpoint said.
pub struct Resumed {
    pub session: Session,
    pub paused: bool,
    pub speed: Option<f64>,
    /// Whether the log or the budget ended the run during the replay.
    pub end: Option<End>,
}

impl Session {
    /// Starts a new run in `folder` (which [`RunFolder::prepare`] made ready).
    pub fn create(folder: RunFolder, config: Config, goals: Vec<Vec<f64>>, options: &Options) -> Result<Self> {
        let run = Run::new(config, goals.clone())?;
        let text = toml::to_string(run.config()).context("serialising the config")?;
        std::fs::write(folder.path(file::CONFIG), text).context("writing config.toml")?;
        let writer = RunWriter::create(&folder, run.config(), &goals)?;
        let log = LogWriter::create(&folder.path(file::INTERVENTIONS))?;
        let recorder = match &options.recording {
            Some(sinks) => Some(Recorder::create(&folder, &options.id, &run, sinks)?),
            None => None,
        };
        Ok(Self::assemble(run, folder, log, Vec::new(), writer, recorder))
    }

    /// Continues the unfinished run of `folder`: from its snapshot if it has
    /// a readable one (else from the start), replays the log's later entries
    /// up to where its checkpoint (or its last logged intervention) says it
    /// had got, rewriting the data files as they were, then hands it over.
    /// The log itself is read, never rewritten. `viewers` see the replay too.
    pub fn resume(folder: RunFolder, goals: Vec<Vec<f64>>, options: &Options, viewers: Vec<Box<dyn Sink>>) -> Result<Resumed> {
        Self::resume_until(folder, goals, options, viewers, false)
    }

    /// Continues the finished run of `folder` with `steps` more steps: makes
    /// the folder unfinished (its `summary.json` goes), replays the run to
    /// its end (from the snapshot a served run keeps, else from the start),
    /// then lands an [`Action::Extend`], on disk before this returns. Cut
    /// short before that, the folder is an unfinished run that a resume
    /// finishes again; after, one that a resume continues.
    pub fn continue_finished(folder: RunFolder, goals: Vec<Vec<f64>>, options: &Options, viewers: Vec<Box<dyn Sink>>, steps: u64) -> Result<Resumed> {
        let log = intervention::read(&folder.path(file::INTERVENTIONS))?;
        if log.last().is_some_and(|x| x.action == Action::Stop) {
            bail!("the run was stopped by a person, not finished by its budget: it cannot be continued");
        }
        let budget = intervention::budget(folder.read_config()?.steps, &log);
        babble_engine::run::check_extend(budget, steps)?;
        match std::fs::remove_file(folder.path(file::SUMMARY)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e).context("removing summary.json"),
            _ => {}
        }
        let mut resumed = Self::resume_until(folder, goals, options, viewers, true)?;
        if resumed.end != Some(End::Finished) {
            bail!("the run did not reach its end when replayed: {:?}", resumed.end);
        }
        resumed.session.land(Action::Extend { steps }).map_err(|e| anyhow::anyhow!("{e}"))?;
        resumed.end = None;
        Ok(resumed)
    }

    /// [`Self::resume`], to the checkpoint, or with `to_end` to where the
    /// run ends.
    fn resume_until(folder: RunFolder, goals: Vec<Vec<f64>>, options: &Options, viewers: Vec<Box<dyn Sink>>, to_end: bool) -> Result<Resumed> {
        let config = folder.read_config()?;
        let log = intervention::read(&folder.path(file::INTERVENTIONS))?;
        let checkpoint = read_checkpoint(&folder.path(file::CHECKPOINT))?;
        let target = checkpoint.map_or(0, |c| c.round).max(log.last().map_or(0, |x| x.round));
        let snapshot = match std::fs::read(folder.path(file::SNAPSHOT)) {
            Ok(bytes) => match decode_snapshot(&bytes, goals.clone(), &log) {
                Ok(s) => Some(s),
                Err(e) => {
                    eprintln!("babble: {}: snapshot not used, replaying from the start: {e:#}", folder.dir().display());
                    None
                }
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(e).context("reading snapshot.bin"),
        };
        let log_writer = LogWriter::append(&folder.path(file::INTERVENTIONS))?;
        let mut session = match snapshot {
            Some(Snapshot { header, run }) => {
                let writer = RunWriter::reopen(&folder, run.config(), &goals, header.writer)?;
                let recorder = match (&options.recording, header.recorder) {
                    (Some(sinks), Some(state)) => Some(Recorder::reopen(&folder, &options.id, &run, sinks, state)?),
                    (Some(sinks), None) => Some(Recorder::create(&folder, &options.id, &run, sinks)?),
                    (None, _) => None,
                };
                let landed = log[..header.landed as usize].to_vec();
                Self::assemble(run, folder, log_writer, landed, writer, recorder)
            }
            None => {
                let run = Run::new(config, goals.clone())?;
                let writer = RunWriter::create(&folder, run.config(), &goals)?;
                let recorder = match &options.recording {
                    Some(sinks) => Some(Recorder::create(&folder, &options.id, &run, sinks)?),
                    None => None,
                };
                Self::assemble(run, folder, log_writer, Vec::new(), writer, recorder)
            }
        };
        session.checkpoint = checkpoint;
        session.viewers = viewers;
        for v in &mut session.viewers {
            v.restored(&session.folder, &session.landed);
        }
        let from = session.landed.len();
        if from > 0 || session.run.rounds() > 0 {
            session.snapshotted = Some((session.run.rounds(), from as u64));
        }
        let end = session.replay(&log[from..], (!to_end).then_some(target), false, |_| {})?;
        Ok(Resumed {
            session,
            paused: checkpoint.is_some_and(|c| c.paused),
            speed: checkpoint.and_then(|c| c.speed),
            end: (end != End::Reached).then_some(end),
        })
    }

    fn assemble(run: Run, folder: RunFolder, log: LogWriter, landed: Vec<Intervention>, writer: RunWriter, recorder: Option<Recorder>) -> Self {
        Self {
            run,
            folder,
            log,
            landed,
            writer: Some(writer),
            recorder,
            viewers: Vec::new(),
            events: Vec::new(),
            checkpoint: None,
            snapshotted: None,
            keep_snapshot: false,
        }
    }

    pub fn run(&self) -> &Run {
        &self.run
    }

    pub fn folder(&self) -> &RunFolder {
        &self.folder
    }

    /// Every intervention landed so far, as logged.
    pub fn landed(&self) -> &[Intervention] {
        &self.landed
    }

    /// The last round's events.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Adds a sink that sees every round and intervention from now on.
    pub fn add_viewer(&mut self, viewer: Box<dyn Sink>) {
        self.viewers.push(viewer);
    }

    /// Runs the next round and feeds its events to the folder, the recording
    /// and the viewers; false once the run is over.
    pub fn round(&mut self) -> Result<bool> {
        self.events.clear();
        if !self.run.round(&mut self.events) {
            return Ok(false);
        }
        let writer = self.writer.as_mut().expect("a session writes until it finishes");
        for e in &self.events {
            writer.record(e)?;
        }
        if let Some(r) = self.recorder.as_mut() {
            r.round(&self.run, &self.events)?;
        }
        for v in &mut self.viewers {
            v.round(&self.run, &self.events);
        }
        Ok(true)
    }

    /// Runs the next short piece of the run ([`Run::work`]: a round, or a
    /// part of an evaluation under way) and feeds its events to the folder,
    /// the recording and the viewers. Drivers that must stay responsive (the
    /// server) call this; the folder is the one [`Self::round`] writes.
    pub fn work(&mut self) -> Result<Work> {
        self.events.clear();
        let work = self.run.work(&mut self.events);
        let writer = self.writer.as_mut().expect("a session writes until it finishes");
        for e in &self.events {
            writer.record(e)?;
        }
        match work {
            Work::Round => {
                if let Some(r) = self.recorder.as_mut() {
                    r.round(&self.run, &self.events)?;
                }
                for v in &mut self.viewers {
                    v.round(&self.run, &self.events);
                }
            }
            _ if !self.events.is_empty() => {
                if let Some(r) = self.recorder.as_mut() {
                    r.events(&self.run, &self.events)?;
                }
                for v in &mut self.viewers {
                    v.round(&self.run, &self.events);
                }
            }
            _ => {}
        }
        Ok(work)
    }

    /// Lands `action` at this round: checks that the run can take it, logs
    /// it (synced to disk), then applies it. Pause, resume, step, stop and
    /// speed change nothing in the run: the driver acts on them.
    pub fn land(&mut self, action: Action) -> Result<Intervention, LandError> {
        intervention::check(&self.run, &action).map_err(LandError::Refused)?;
        let x = Intervention { round: self.run.rounds(), step: self.run.steps(), action };
        self.log.append_entry(&x).map_err(LandError::Io)?;
        self.apply(&x).map_err(LandError::Io)?;
        Ok(x)
    }

    /// Applies a logged intervention and tells the sinks.
    fn apply(&mut self, x: &Intervention) -> Result<()> {
        intervention::apply(&mut self.run, &x.action).with_context(|| format!("landing {} at round {}", x.action.name(), x.round))?;
        if let Some(r) = self.recorder.as_ref() {
            r.intervention(x)?;
        }
        for v in &mut self.viewers {
            v.intervention(&self.run, x);
        }
        self.landed.push(x.clone());
        Ok(())
    }

    /// Runs round by round, landing each entry of `log` at its round, until
    /// the budget is spent, a logged stop, or `until_round` rounds. With
    /// `write_log` the entries are appended to this session's log (a replay
    /// into a new folder); without, they are already in it (a resume).
    /// `progress` sees the run after each round.
    pub fn replay(&mut self, log: &[Intervention], until_round: Option<u64>, write_log: bool, mut progress: impl FnMut(&Run)) -> Result<End> {
        let mut next = 0;
        loop {
            while let Some(x) = log.get(next).filter(|x| x.round <= self.run.rounds()) {
                if x.round < self.run.rounds() {
                    bail!("the log's entry at round {} comes after round {} ran", x.round, self.run.rounds());
                }
                if write_log {
                    self.log.append_entry(x)?;
                }
                self.apply(x)?;
                next += 1;
                if x.action == Action::Stop {
                    return Ok(End::Stopped);
                }
            }
            if until_round.is_some_and(|r| self.run.rounds() >= r) {
                return Ok(End::Reached);
            }
            if !self.round()? {
                return Ok(End::Finished);
            }
            progress(&self.run);
        }
    }

    /// Pushes the folder's buffered rows and the recording to disk.
    pub fn flush(&mut self) -> Result<()> {
        if let Some(w) = self.writer.as_mut() {
            w.flush()?;
        }
        if let Some(r) = self.recorder.as_mut() {
            r.write()?;
        }
        Ok(())
    }

    /// Flushes and writes `checkpoint.json`, unless nothing changed since
    /// the last one (so an idle run writes nothing).
    pub fn checkpoint(&mut self, paused: bool, speed: Option<f64>) -> Result<()> {
        let c = Checkpoint { round: self.run.rounds(), step: self.run.steps(), paused, speed };
        if self.checkpoint == Some(c) {
            return Ok(());
        }
        self.flush()?;
        write_atomic(&self.folder.path(file::CHECKPOINT), &serde_json::to_vec_pretty(&c)?)?;
        self.checkpoint = Some(c);
        Ok(())
    }

    /// Writes `snapshot.bin` (and `checkpoint.json`): the run's whole state
    /// now, from which [`Self::resume`] goes on without replaying what came
    /// before. Returns the snapshot's size in bytes.
    pub fn snapshot(&mut self, paused: bool, speed: Option<f64>) -> Result<usize> {
        let writer = self.writer.as_mut().expect("a session writes until it finishes").state()?;
        let recorder = self.recorder.as_mut().map(Recorder::state).transpose()?;
        let header = Header { round: self.run.rounds(), step: self.run.steps(), landed: self.landed.len() as u64, writer, recorder };
        let bytes = encode_snapshot(&header, &self.run.snapshot())?;
        write_atomic(&self.folder.path(file::SNAPSHOT), &bytes)?;
        self.snapshotted = Some((header.round, header.landed));
        self.checkpoint(paused, speed)?;
        Ok(bytes.len())
    }

    /// Lets [`Self::finish`] leave the last snapshot in the folder, so that
    /// [`Self::continue_finished`] starts from it rather than replaying the
    /// whole run (the server's runs; a finished run of the command line
    /// keeps no snapshot).
    pub fn keep_snapshot_when_finished(&mut self) {
        self.keep_snapshot = true;
    }

    /// Whether the run moved (or was steered) since the last snapshot.
    pub fn changed_since_snapshot(&self) -> bool {
        self.snapshotted != Some((self.run.rounds(), self.landed.len() as u64))
    }

    /// Writes `regions.json` and `summary.json` (and the clock's or the playground's figures),
    /// closes the recording, and removes the checkpoint: the folder is a
    /// finished run.
    pub fn finish(mut self) -> Result<Summary> {
        if let Some(r) = self.recorder.take() {
            r.finish()?;
        }
        let summary = self.writer.take().expect("finished once").finish(&self.run)?;
        if let Some(m) = &summary.maturation {
            // The data files are complete; a missing font only costs the figures.
            if let Err(e) = crate::report::maturation::figures(self.folder.dir(), m, &summary.name) {
                eprintln!("warning: maturation figures of {} not drawn: {e:#}", self.folder.dir().display());
            }
        }
        if let Some(p) = &summary.playground
            && let Err(e) = crate::report::playground::figures(self.folder.dir(), p, &summary.name)
        {
            eprintln!("warning: the behaviour figure of {} not drawn: {e:#}", self.folder.dir().display());
        }
        let ends = if self.keep_snapshot { &[file::CHECKPOINT][..] } else { &[file::CHECKPOINT, file::SNAPSHOT][..] };
        for &f in ends {
            match std::fs::remove_file(self.folder.path(f)) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(e).with_context(|| format!("removing {f}"));
                }
                _ => {}
            }
        }
        Ok(summary)
    }
}

/// `snapshot.bin`: the magic, the format version, the header's length, the
/// header (what the folder's writers need to go on), then the engine's own
/// snapshot of the run ([`Run::snapshot`]).
const MAGIC: &[u8; 16] = b"babble session\n\0";
const VERSION: u32 = 2;

/// What a snapshot holds beside the engine's state.
#[derive(Serialize, Deserialize)]
struct Header {
    round: u64,
    step: u64,
    /// Log entries landed by then; the later ones are replayed on resume.
    landed: u64,
    writer: WriterState,
    recorder: Option<RecorderState>,
}

/// A snapshot read back.
struct Snapshot {
    header: Header,
    run: Run,
}

fn encode_snapshot(header: &Header, engine: &[u8]) -> Result<Vec<u8>> {
    let head = postcard::to_stdvec(header).context("encoding the snapshot's header")?;
    let mut out = Vec::with_capacity(MAGIC.len() + 12 + head.len() + engine.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(head.len() as u64).to_le_bytes());
    out.extend_from_slice(&head);
    out.extend_from_slice(engine);
    Ok(out)
}

/// Reads a snapshot of a run whose log is `log`, and checks that they agree.
fn decode_snapshot(bytes: &[u8], goals: Vec<Vec<f64>>, log: &[Intervention]) -> Result<Snapshot> {
    let rest = bytes.strip_prefix(MAGIC.as_slice()).context("not a babble session snapshot")?;
    let (version, rest) = rest.split_at_checked(4).context("truncated")?;
    let version = u32::from_le_bytes(version.try_into().expect("4 bytes"));
    if version != VERSION {
        bail!("snapshot format {version}; this babble reads {VERSION}");
    }
    let (len, rest) = rest.split_at_checked(8).context("truncated")?;
    let len = usize::try_from(u64::from_le_bytes(len.try_into().expect("8 bytes"))).context("header length")?;
    let (head, engine) = rest.split_at_checked(len).context("truncated")?;
    let header: Header = postcard::from_bytes(head).context("decoding the header")?;
    let run = Run::restore(engine, goals)?;
    if (run.rounds(), run.steps()) != (header.round, header.step) {
        bail!("the header says round {} step {}, the run is at round {} step {}", header.round, header.step, run.rounds(), run.steps());
    }
    let landed = usize::try_from(header.landed).ok().filter(|&n| n <= log.len()).context("the snapshot knows more interventions than the log")?;
    if log[..landed].last().is_some_and(|x| x.round > header.round) || log.get(landed).is_some_and(|x| x.round < header.round) {
        bail!("the snapshot at round {} disagrees with the log", header.round);
    }
    Ok(Snapshot { header, run })
}

/// `checkpoint.json`, if there is one.
pub fn read_checkpoint(path: &Path) -> Result<Option<Checkpoint>> {
    match std::fs::read(path) {
        Ok(bytes) => Ok(Some(serde_json::from_slice(&bytes).with_context(|| format!("reading {}", path.display()))?)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("reading {}", path.display())),
    }
}

/// Writes through a temporary file, synced, and a rename, so that a crash
/// leaves the old file or the new one, never half of one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let mut f = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    f.write_all(bytes).and_then(|()| f.sync_all()).with_context(|| format!("writing {}", tmp.display()))?;
    drop(f);
    std::fs::rename(&tmp, path).with_context(|| format!("renaming {}", tmp.display()))?;
    if let Some(dir) = path.parent() {
        // The rename is durable once the directory is.
        File::open(dir).and_then(|d| d.sync_all()).with_context(|| format!("syncing {}", dir.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use babble_engine::goal_selection::ModeProbabilities;
    use babble_engine::strategy::StrategyKind;

    fn folder(name: &str) -> crate::run_folder::Scratch {
        crate::run_folder::Scratch::new(&format!("session-{name}"))
    }

    fn config(strategy: &str) -> Config {
        Config::new(StrategyKind::parse(strategy).expect("a strategy"), 6000).with_seed(4).with_dofs(7).with_evaluation_every(1500)
    }

    fn goals() -> Vec<Vec<f64>> {
        vec![vec![30.0, 10.0], vec![20.0, -30.0], vec![45.0, 5.0], vec![10.0, 40.0]]
    }

    const DATA: [&str; 5] = [file::GOALS, file::EVALUATION, file::REGIONS, file::SUMMARY, file::INTERVENTIONS];

    /// The interventions both runs get, by round (once: a resume may have
    /// replayed them already).
    fn steer(s: &mut Session) {
        if s.landed().iter().any(|x| x.round == s.run().rounds()) {
            return;
        }
        match s.run().rounds() {
            5 => drop(s.land(Action::Goals { goals: vec![vec![25.0, 5.0]], island: false })),
            // An island (refused by strategies that open none), closed at round 10.
            6 => drop(s.land(Action::Goals { goals: vec![vec![40.0, -20.0]], island: true })),
            9 => drop(s.land(Action::Modes { modes: ModeProbabilities { p1: 0.4, p2: 0.4, p3: 0.2 } })),
            10 => drop(s.land(Action::RemoveIsland { island: 0 })),
            _ => {}
        }
    }

    fn uninterrupted(strategy: &str) -> crate::run_folder::Scratch {
        let f = folder(&format!("{strategy}-whole"));
        let mut s = Session::create(f.clone(), config(strategy), goals(), &Options::default()).unwrap();
        loop {
            steer(&mut s);
            if !s.round().unwrap() {
                break;
            }
        }
        s.finish().unwrap();
        f
    }

    /// A run snapshotted at round 7, run on to round 12 (rows the snapshot
    /// did not see), dropped as a crash would; then resumed: its folder is
    /// the uninterrupted run's, byte for byte.
    #[test]
    fn a_run_resumed_from_its_snapshot_is_the_uninterrupted_run() {
        for strategy in ["sagg-riac", "mcsagg-riac", "actuator-riac"] {
            let whole = uninterrupted(strategy);
            let f = folder(&format!("{strategy}-resumed"));
            let mut s = Session::create(f.clone(), config(strategy), goals(), &Options::default()).unwrap();
            while s.run().rounds() < 12 {
                steer(&mut s);
                if s.run().rounds() == 7 {
                    assert!(s.snapshot(false, Some(500.0)).unwrap() > 1000);
                }
                assert!(s.round().unwrap());
            }
            s.flush().unwrap();
            drop(s);
            let r = Session::resume(f.clone(), goals(), &Options::default(), Vec::new()).unwrap();
            assert_eq!(r.speed, Some(500.0));
            let mut s = r.session;
            let last_logged = s.landed().last().map_or(0, |x| x.round);
            assert_eq!(s.run().rounds(), last_logged.max(7), "{strategy}: from the snapshot at round 7 to the last logged intervention");
            loop {
                steer(&mut s);
                if !s.round().unwrap() {
                    break;
                }
            }
            s.finish().unwrap();
            for name in DATA.iter().chain(strategy.starts_with("mcsagg").then_some(&file::MATURATION)) {
                assert!(std::fs::read(f.path(name)).unwrap() == std::fs::read(whole.path(name)).unwrap(), "{strategy}: {name} differs");
            }
            assert!(!f.path(file::SNAPSHOT).exists() && !f.path(file::CHECKPOINT).exists());
        }
    }

    /// A damaged snapshot is not trusted: the resume replays from the start.
    #[test]
    fn a_corrupt_snapshot_falls_back_to_a_replay() {
        let whole = uninterrupted("sagg-riac");
        let f = folder("corrupt");
        let mut s = Session::create(f.clone(), config("sagg-riac"), goals(), &Options::default()).unwrap();
        while s.run().rounds() < 11 {
            steer(&mut s);
            assert!(s.round().unwrap());
        }
        s.snapshot(false, None).unwrap();
        drop(s);
        let path = f.path(file::SNAPSHOT);
        let mut bytes = std::fs::read(&path).unwrap();
        let n = bytes.len();
        bytes.truncate(n / 2);
        std::fs::write(&path, bytes).unwrap();
        let mut s = Session::resume(f.clone(), goals(), &Options::default(), Vec::new()).unwrap().session;
        assert_eq!(s.run().rounds(), 11, "replayed to the checkpoint");
        while s.round().unwrap() {}
        s.finish().unwrap();
        for name in DATA {
            assert!(std::fs::read(f.path(name)).unwrap() == std::fs::read(whole.path(name)).unwrap(), "{name} differs");
        }
    }

    /// Refused interventions leave nothing in the log; accepted ones are
    /// on disk when `land` returns.
    #[test]
    fn landing_checks_before_it_logs() {
        let f = folder("land");
        let mut s = Session::create(f.clone(), config("sagg-random"), goals(), &Options::default()).unwrap();
        let modes = ModeProbabilities { p1: 0.4, p2: 0.4, p3: 0.2 };
        assert!(matches!(s.land(Action::Modes { modes }), Err(LandError::Refused(_))));
        assert!(matches!(s.land(Action::Goals { goals: vec![vec![500.0, 0.0]], island: false }), Err(LandError::Refused(_))));
        assert_eq!(std::fs::read(f.path(file::INTERVENTIONS)).unwrap(), b"");
        s.land(Action::Goals { goals: vec![vec![20.0, 0.0]], island: false }).unwrap();
        let log = intervention::read(&f.path(file::INTERVENTIONS)).unwrap();
        assert_eq!(log.len(), 1);
    }
}
