//! What a running experiment shares with its viewers: a status and a bounded
//! journal of the events worth drawing, each serialised once.
//!
//! The experiment's thread appends under a mutex it holds for microseconds;
//! each viewer copies the journal's tail since its own cursor (cheap `Arc`
//! clones) at its own pace. Nobody waits on a viewer, and no viewer has a
//! queue of its own that could grow: one that falls behind the journal, or
//! too far behind its head, gets a fresh snapshot instead of the backlog.

use std::collections::VecDeque;
use std::sync::Arc;

use babble_engine::Event;
use babble_engine::goal_selection::{Mode, ModeProbabilities};
use babble_engine::region_tree::RegionParams;
use babble_engine::strategy::IacParams;
use serde::Serialize;
use utoipa::ToSchema;

/// Events kept for snapshots. Goals of the arm arrive a few per second, so this
/// holds hours of a live run; past it the oldest are dropped (the run folder
/// keeps them all).
pub const JOURNAL_CAP: usize = 200_000;

/// A viewer further behind than this gets a snapshot rather than a delta.
pub const MAX_DELTA: usize = 5_000;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Replaying its log to where it was before a restart.
    Resuming,
    Running,
    Paused,
    /// Stopped by a person before its budget was spent; its folder is complete.
    Stopped,
    /// Its budget is spent; its folder is complete.
    Finished,
    /// It broke; `error` says why. Its folder holds what was done.
    Failed,
    /// Found on disk after a restart, unfinished; `resume` continues it.
    Interrupted,
}

impl Status {
    pub fn is_over(self) -> bool {
        matches!(self, Status::Stopped | Status::Finished | Status::Failed)
    }

    pub fn is_live(self) -> bool {
        matches!(self, Status::Resuming | Status::Running | Status::Paused)
    }
}

/// The changing part of an experiment, as the list and every delta show it.
#[derive(Clone, Debug, PartialEq, Serialize, ToSchema)]
pub struct Progress {
    pub status: Status,
    /// Steps done (micro-actions, or experimentations for episodic bodies).
    pub step: u64,
    /// The step budget now: the config's, raised by each extension
    /// (`POST /experiments/{id}/continue`).
    pub budget: u64,
    /// Rounds done: goals (with their sub-goals) or motor commands.
    pub rounds: u64,
    /// Steps per second over the last second or so.
    pub steps_per_s: f64,
    /// The pace cap, if any.
    pub speed: Option<f64>,
    /// Rounds left before a single-step request pauses the run again.
    pub stepping: Option<u64>,
    /// The evaluation under way: test goals reached so far, and in all.
    pub evaluating: Option<[usize; 2]>,
    /// p1/p2/p3 now, for strategies that have them.
    #[schema(value_type = Option<Object>)]
    pub modes: Option<ModeProbabilities>,
    /// g_max, ζ and candidate cuts now, for strategies with a region tree.
    #[schema(value_type = Option<Object>)]
    pub regions: Option<RegionParams>,
    /// ε, C1, τ, θ, candidates and split now, for IAC.
    #[schema(value_type = Option<Object>)]
    pub iac: Option<IacParams>,
    /// The islands of exploration open now (their radius grows), for the
    /// strategies that open them: SAGG-RIAC and SAGG-Random.
    #[schema(value_type = Option<Vec<Object>>)]
    pub islands: Option<Vec<babble_engine::social::island::IslandView>>,
    pub error: Option<String>,
}

impl Progress {
    /// An experiment at step 0 of `budget` with nothing set yet.
    pub fn new(status: Status, budget: u64) -> Self {
        Self {
            status,
            step: 0,
            budget,
            rounds: 0,
            steps_per_s: 0.0,
            speed: None,
            stepping: None,
            evaluating: None,
            modes: None,
            regions: None,
            iac: None,
            islands: None,
            error: None,
        }
    }
}

/// One leaf of the region tree now, for drawing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Leaf {
    pub id: usize,
    pub bounds: Vec<[f64; 2]>,
    pub interest: f64,
    pub samples: usize,
    pub created_at: u64,
}

pub struct Live {
    pub progress: Progress,
    /// Bumped on every change, so viewers can tell there is something to send.
    pub version: u64,
    journal: VecDeque<Arc<str>>,
    /// Sequence number of the journal's first entry (entries before it were dropped).
    base: u64,
    /// The leaves with their interest, as JSON, and when that last changed.
    pub leaves: Arc<str>,
    pub leaves_version: u64,
    /// The body's posture now, as JSON.
    pub pose: Arc<str>,
}

/// What a viewer is sent next.
pub enum Update {
    Nothing,
    Delta { events: Vec<Arc<str>>, head: u64 },
    Snapshot { events: Vec<Arc<str>>, head: u64, dropped: u64 },
}

impl Live {
    pub fn new(progress: Progress) -> Self {
        Self { progress, version: 1, journal: VecDeque::new(), base: 0, leaves: Arc::from("[]"), leaves_version: 0, pose: Arc::from("[]") }
    }

    /// Sequence number the next entry will get.
    pub fn head(&self) -> u64 {
        self.base + self.journal.len() as u64
    }

    /// Journals `event` if a viewer would draw it: finished goals (not their
    /// sub-goals), social goals as soon as chosen, splits, evaluations, and
    /// whatever the engine reports that this server does not know yet.
    pub fn push_event(&mut self, event: &Event) {
        let keep = match event {
            Event::AttemptFinished { subgoal, .. } => subgoal.is_none(),
            Event::GoalChosen { mode, .. } => *mode == Mode::Social,
            _ => true,
        };
        if keep {
            self.push_json(serde_json::to_string(event).expect("events serialise"));
        }
    }

    /// Journals a server-side entry (an intervention, a status change).
    pub fn push_json(&mut self, json: String) {
        if self.journal.len() == JOURNAL_CAP {
            self.journal.pop_front();
            self.base += 1;
        }
        self.journal.push_back(Arc::from(json));
        self.version += 1;
    }

    /// Empties the journal; every viewer's next message is a snapshot (the
    /// sequence skips a number so that no cursor can match the new journal).
    pub fn reset(&mut self) {
        self.base = self.head() + 1;
        self.journal.clear();
        self.version += 1;
    }

    pub fn set_leaves(&mut self, json: String) {
        self.leaves = Arc::from(json);
        self.leaves_version += 1;
        self.version += 1;
    }

    /// What a viewer whose cursor is `seen` should get.
    pub fn update(&self, seen: Option<u64>) -> Update {
        let head = self.head();
        match seen {
            Some(s) if s >= self.base && s <= head && head - s <= MAX_DELTA as u64 => {
                if s == head {
                    return Update::Nothing;
                }
                let from = (s - self.base) as usize;
                Update::Delta { events: self.journal.range(from..).cloned().collect(), head }
            }
            _ => Update::Snapshot { events: self.journal.iter().cloned().collect(), head, dropped: self.base },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn live() -> Live {
        Live::new(Progress::new(Status::Running, 1000))
    }

    #[test]
    fn viewers_get_tails_then_snapshots_when_far_behind() {
        let mut l = live();
        assert!(matches!(l.update(None), Update::Snapshot { head: 0, .. }));
        for i in 0..10 {
            l.push_json(format!("{i}"));
        }
        assert!(matches!(l.update(Some(10)), Update::Nothing));
        match l.update(Some(7)) {
            Update::Delta { events, head } => {
                assert_eq!(head, 10);
                assert_eq!(events.iter().map(|e| e.to_string()).collect::<Vec<_>>(), ["7", "8", "9"]);
            }
            _ => panic!("expected a delta"),
        }
        for i in 0..MAX_DELTA {
            l.push_json(format!("{i}"));
        }
        assert!(matches!(l.update(Some(7)), Update::Snapshot { .. }), "too far behind");
        assert!(matches!(l.update(Some(10)), Update::Delta { .. }), "exactly MAX_DELTA behind");
        let head = l.head();
        l.reset();
        assert!(matches!(l.update(Some(head)), Update::Snapshot { .. }), "a reset sends everyone a snapshot");
        l.push_json("x".into());
        assert!(matches!(l.update(Some(head)), Update::Snapshot { .. }));
        assert!(matches!(l.update(Some(l.head())), Update::Nothing));
    }

    #[test]
    fn the_journal_is_bounded() {
        let mut l = live();
        for i in 0..JOURNAL_CAP + 5 {
            l.push_json(format!("{i}"));
        }
        assert_eq!(l.head(), (JOURNAL_CAP + 5) as u64);
        match l.update(Some(2)) {
            Update::Snapshot { events, dropped, .. } => {
                assert_eq!(dropped, 5);
                assert_eq!(events.len(), JOURNAL_CAP);
                assert_eq!(&*events[0], "5");
            }
            _ => panic!("a cursor before the journal gets a snapshot"),
        }
    }
}
