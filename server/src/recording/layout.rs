//! The viewer's layout for a recording: a Rerun blueprint sent into
//! `recording.rrd` when it is created, so that a person opening it sees the
//! run as the dashboard shows it rather than Rerun's guess. On the left the
//! space the strategy explores (the goal space S′ with every goal chosen so
//! far, or IAC's SM(t) with every action) and the body; on the right the
//! curves, each over its whole timeline, then the interventions.

use anyhow::{Context, Result};
use babble_engine::Run;
use babble_engine::config::BodyKind;
use babble_engine::strategy::StrategyKind;
use rerun::blueprint::{Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial2DView, Spatial3DView, TextLogView, TimeSeriesView, Vertical};
use rerun::external::re_log_types::{LogMsg, StoreKind};
use rerun::external::re_sdk_types::blueprint::archetypes::{TimeAxis, VisibleTimeRanges, VisualBounds2D};
use rerun::external::re_sdk_types::datatypes::{Range1D, Range2D, TimeRange, VisibleTimeRange};
use rerun::{RecordingStream, RecordingStreamBuilder};

/// The blueprint path of a view.
fn path_of(v: &ContainerLike) -> String {
    match v {
        ContainerLike::View(view) => view.blueprint_path().to_string(),
        _ => unreachable!("a view"),
    }
}

/// A recording's views, and the properties Rerun's Rust API does not set.
struct Layout {
    root: ContainerLike,
    /// Spatial views that show their entities' whole history on the `step`
    /// timeline (they show only the latest row otherwise: the last goal, not
    /// all of them).
    whole: Vec<String>,
    /// The curves, whose time axis spans the whole run (a live stream
    /// otherwise shows the last thousand steps or so).
    curves: Vec<String>,
    /// A view and the x and y ranges it shows (the arm's reach, so that it
    /// does not zoom onto each posture).
    bounds: Option<(String, [[f64; 2]; 2])>,
}

/// The views of `run`'s recording, as blueprint paths.
fn layout(run: &Run) -> Layout {
    let config = run.config();
    let (mut left, mut whole): (Vec<ContainerLike>, Vec<String>) = (Vec::new(), Vec::new());
    let mut history = |v: ContainerLike| {
        whole.push(path_of(&v));
        v
    };
    if config.strategy.is_goal_babbling() {
        let name = if config.body == BodyKind::Quadruped { "Goal space S′ (u, v)" } else { "Goal space S′" };
        left.push(history(Spatial2DView::new(name).with_origin("goal_space").with_contents(["+ /goal_space/**", "- /goal_space/goals_3d"]).into()));
    }
    if run.strategy().iac().is_some() && config.command_space().is_some() {
        left.push(history(Spatial2DView::new("Sensorimotor space SM(t)").with_origin("sensorimotor").into()));
    }
    let mut bounds = None;
    match config.body {
        BodyKind::Arm | BodyKind::EpisodicArm => {
            let arm: ContainerLike = Spatial2DView::new("Arm").with_origin("arm").into();
            let r = config.reach().unwrap_or(50.0);
            bounds = Some((path_of(&arm), [[-0.1 * r, 1.1 * r], [-1.1 * r, 1.1 * r]]));
            left.push(arm);
        }
        BodyKind::Quadruped => left.push(Spatial3DView::new("Body").with_origin("body").into()),
        BodyKind::Playground => left.push(Spatial2DView::new("Mat, from above").with_origin("playground").into()),
    }
    let curve = |name: &str, entity: &str| -> ContainerLike { TimeSeriesView::new(name).with_origin(entity).into() };
    let mut right = vec![curve("Test error", "curves/test_error")];
    if config.strategy.is_goal_babbling() {
        right.push(curve("Competence of each goal", "curves/competence"));
    }
    if config.strategy == StrategyKind::Iac {
        right.push(curve("Prediction error of each action", "curves/prediction_error"));
    }
    if run.strategy().regions().is_some() {
        right.push(curve("Largest interest among the regions", "curves/interest"));
    }
    if config.strategy == StrategyKind::McsaggRiac {
        right.push(curve("ψ(t), the maturational clock", "curves/psi"));
    }
    if config.body == BodyKind::Playground {
        right.push(curve("Behaviour (Fig. 2)", "behaviour"));
    }
    let curves = right.iter().map(path_of).collect();
    right.push(TextLogView::new("Interventions").with_origin("interventions").into());
    let root = Horizontal::new([Vertical::new(left).into(), Vertical::new(right).into()]).with_column_shares([0.55, 0.45]);
    Layout { root: root.into(), whole, curves, bounds }
}

/// Sends `run`'s layout into `rec`, active and the default for babble's
/// recordings. Rerun's Rust blueprint API sets no view property (time
/// ranges, time axes), so the blueprint is built in memory and they are
/// added to it as rows of its own store before it is sent.
pub fn send(rec: &RecordingStream, run: &Run) -> Result<()> {
    let Layout { root, whole, curves, bounds } = layout(run);
    let (scratch, storage) = RecordingStreamBuilder::new("babble").send_properties(false).memory().context("a blueprint in memory")?;
    Blueprint::new(root).with_auto_views(false).send(&scratch, BlueprintActivation { make_active: true, make_default: true })?;
    scratch.flush_blocking().context("flushing the blueprint")?;
    let msgs = storage.take();
    let blueprint = msgs
        .iter()
        .find_map(|m| match m {
            LogMsg::SetStoreInfo(info) if info.info.store_id.kind() == StoreKind::Blueprint => Some(info.info.store_id.clone()),
            _ => None,
        })
        .context("the blueprint has no store")?;
    let mut activation = None;
    let mut ours = Vec::new();
    for m in msgs {
        match m {
            LogMsg::BlueprintActivationCommand(cmd) if cmd.blueprint_id == blueprint => activation = Some(cmd),
            m if m.store_id() == &blueprint => ours.push(m),
            _ => {} // the scratch recording's own rows
        }
    }
    let activation = activation.context("the blueprint has no activation")?;
    let (ranges, range_rows) =
        RecordingStreamBuilder::new("babble").recording_id(blueprint.recording_id().clone()).blueprint().memory().context("the blueprint's time ranges")?;
    ranges.set_time_sequence("blueprint", 0);
    let everything = VisibleTimeRanges::new([VisibleTimeRange { timeline: "step".into(), range: TimeRange::EVERYTHING }]);
    for view in &whole {
        ranges.log(format!("{view}/VisibleTimeRanges"), &everything)?;
    }
    let run_long = TimeAxis::new().with_view_range(TimeRange::EVERYTHING);
    for view in &curves {
        ranges.log(format!("{view}/TimeAxis"), &run_long)?;
    }
    if let Some((view, [x, y])) = bounds {
        ranges.log(format!("{view}/VisualBounds2D"), &VisualBounds2D::new(Range2D { x_range: Range1D(x), y_range: Range1D(y) }))?;
    }
    ranges.flush_blocking().context("flushing the time ranges")?;
    ours.extend(range_rows.take().into_iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..)) && m.store_id() == &blueprint));
    rec.send_blueprint(ours, activation);
    Ok(())
}
