//! The JSON API: small handlers over [`State`](super::state::State); every route is in the OpenAPI
//! document (`GET /api/openapi.json`).

use std::sync::Arc;

use axum::Json;
use axum::body::Body as HttpBody;
use axum::extract::{Path, State as AxState};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use babble_engine::body::PlaygroundConfig;
use babble_engine::config::BodyKind;
use babble_engine::goal_selection::ModeProbabilities;
use babble_engine::region_tree::RegionParams;
use babble_engine::run::IslandError;
use babble_engine::run::{DemonstrationError, check_goal};
use babble_engine::social::teacher::arm_posture;
use babble_engine::strategy::{IacParams, StrategyKind};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::{ApiError, Body, ErrorBody};
use super::experiment::{Experiment, Landed, lock};
use super::live::{Progress, Status};
use super::state::{AppState, CreateRequest, check_speed};
use crate::assets;
use crate::intervention::{Action, Intervention};
use crate::run_folder::{self, RunFolder};

/// Most goals one `POST …/goals` may carry.
pub const MAX_GOALS: usize = 100;

#[derive(Serialize, ToSchema)]
pub struct Health {
    pub status: &'static str,
    pub version: &'static str,
    pub experiments: usize,
    /// Where recordings stream live (`rerun --connect URL`), if they do.
    pub rerun_proxy: Option<String>,
    /// Rerun's web viewer, connected to the recordings, if served (`--rerun-web`).
    pub rerun_viewer: Option<String>,
}

/// Liveness, version and the number of experiments.
#[utoipa::path(get, path = "/api/health", responses((status = 200, body = Health)))]
pub async fn health(AxState(state): AxState<AppState>) -> Json<Health> {
    Json(Health {
        status: "ok",
        version: env!("CARGO_PKG_VERSION"),
        experiments: state.list().len(),
        rerun_proxy: state.settings.rerun.connect.clone(),
        rerun_viewer: state.settings.rerun_viewer.clone(),
    })
}

#[derive(Serialize, ToSchema)]
pub struct Preset {
    pub name: String,
    pub strategy: String,
    pub body: String,
    pub dofs: usize,
    pub steps: u64,
}

/// The presets experiments can be created from.
#[utoipa::path(get, path = "/api/presets", responses((status = 200, body = [Preset])))]
pub async fn presets(AxState(state): AxState<AppState>) -> Result<Json<Vec<Preset>>, ApiError> {
    let a = &state.settings.assets;
    let mut out = Vec::new();
    for name in assets::preset_names(a)? {
        let config = assets::load_config(a, &name, &[])?;
        out.push(Preset { strategy: config.strategy.as_str().to_owned(), body: enum_str(&config.body), dofs: config.dofs(), steps: config.steps, name });
    }
    Ok(Json(out))
}

pub(crate) fn enum_str(v: &impl Serialize) -> String {
    serde_json::to_value(v).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
}

/// An experiment as the list shows it.
#[derive(Serialize, ToSchema)]
pub struct ExperimentInfo {
    pub id: String,
    pub name: String,
    pub preset: String,
    pub strategy: String,
    pub body: String,
    pub dofs: usize,
    pub seed: u64,
    /// The goal space S', one [lo, hi] per dimension.
    pub goal_space: Vec<[f64; 2]>,
    /// The goal space's axis names: `x`, `y` for the arm; `u`, `v`, `θ` for the quadruped.
    pub goal_axes: Vec<String>,
    /// Radius of the arm's reachable half disc x ≥ 0, where known.
    pub reach: Option<f64>,
    /// min_C, the floor of a goal's competence (`competence.min`): the
    /// competence colour key runs from it to 0.
    pub competence_min: f64,
    /// ψ_max of the maturational clock, for strategies that have one (McSAGG-RIAC).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi_max: Option<f64>,
    /// IAC's sensorimotor space SM(t), which its regions cut; absent for other strategies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensorimotor: Option<SensorimotorSpace>,
    /// The playground's mat (its `[playground]` config), for drawing it; absent for other bodies.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub mat: Option<PlaygroundConfig>,
    #[serde(flatten)]
    pub progress: Progress,
}

/// A space with named axes.
#[derive(Serialize, ToSchema)]
pub struct SensorimotorSpace {
    /// One [lo, hi] per dimension.
    pub space: Vec<[f64; 2]>,
    pub axes: Vec<String>,
    /// The two axes a 2-D view shows first.
    pub view: [usize; 2],
}

pub fn info(e: &Experiment) -> ExperimentInfo {
    info_with(e, e.progress())
}

/// [`info`] with the progress given (for callers that hold the live lock).
pub fn info_with(e: &Experiment, progress: Progress) -> ExperimentInfo {
    let c = &e.config;
    ExperimentInfo {
        id: e.id.clone(),
        name: c.name.clone(),
        preset: e.preset.clone(),
        strategy: c.strategy.as_str().to_owned(),
        body: enum_str(&c.body),
        dofs: c.dofs(),
        seed: c.seed,
        goal_space: e.goal_space.intervals().to_vec(),
        goal_axes: c.goal_axes().iter().map(|s| s.to_string()).collect(),
        reach: e.reach,
        competence_min: c.competence.min,
        psi_max: (c.strategy == StrategyKind::McsaggRiac).then_some(c.maturation.clock.psi_max),
        sensorimotor: c.command_space().filter(|_| c.strategy == StrategyKind::Iac).map(|c| SensorimotorSpace {
            space: c.bounds.intervals().to_vec(),
            axes: c.axes,
            view: c.view,
        }),
        mat: (c.body == BodyKind::Playground).then(|| c.playground.clone()),
        progress,
    }
}

/// One experiment in full.
#[derive(Serialize, ToSchema)]
pub struct ExperimentDetail {
    #[serde(flatten)]
    pub info: ExperimentInfo,
    /// The config it started with (live changes are in the event log).
    #[schema(value_type = Object)]
    pub config: serde_json::Value,
    /// `summary.json`, once the run is over.
    #[schema(value_type = Option<Object>)]
    pub summary: Option<serde_json::Value>,
    /// Files of the run folder that exist now (download with `…/files/{name}`).
    pub files: Vec<String>,
}

#[derive(Serialize, ToSchema)]
pub struct Created {
    pub id: String,
}

/// Creates an experiment from a preset (with overrides) and starts it.
#[utoipa::path(post, path = "/api/experiments", request_body = CreateRequest,
    responses((status = 201, body = Created), (status = 422, body = ErrorBody), (status = 429, body = ErrorBody)))]
pub async fn create(AxState(state): AxState<AppState>, Body(req): Body<CreateRequest>) -> Result<(StatusCode, Json<Created>), ApiError> {
    let exp = tokio::task::spawn_blocking(move || state.create(req)).await.map_err(ApiError::internal)??;
    Ok((StatusCode::CREATED, Json(Created { id: exp.id.clone() })))
}

/// Every experiment: live ones and those found on disk.
#[utoipa::path(get, path = "/api/experiments", responses((status = 200, body = [ExperimentInfo])))]
pub async fn list(AxState(state): AxState<AppState>) -> Json<Vec<ExperimentInfo>> {
    Json(state.list().iter().map(|e| info(e)).collect())
}

/// One experiment: config, status, step, steps/s, summary, files.
#[utoipa::path(get, path = "/api/experiments/{id}", params(("id" = String, Path)),
    responses((status = 200, body = ExperimentDetail), (status = 404, body = ErrorBody)))]
pub async fn get(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<Json<ExperimentDetail>, ApiError> {
    let e = state.get(&id)?;
    let summary = lock(&e.summary).as_ref().map(serde_json::to_value).transpose().map_err(ApiError::internal)?;
    let files = RunFolder::new(&e.dir).existing().into_iter().map(str::to_owned).collect();
    Ok(Json(ExperimentDetail { info: info(&e), config: serde_json::to_value(&e.config).map_err(ApiError::internal)?, summary, files }))
}

/// Stops the experiment if it runs, forgets it, and deletes its run folder.
#[utoipa::path(delete, path = "/api/experiments/{id}", params(("id" = String, Path)),
    responses((status = 204), (status = 404, body = ErrorBody)))]
pub async fn delete(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<StatusCode, ApiError> {
    tokio::task::spawn_blocking(move || state.delete(&id)).await.map_err(ApiError::internal)??;
    Ok(StatusCode::NO_CONTENT)
}

async fn act(state: &AppState, id: &str, action: Action) -> Result<Json<Landed>, ApiError> {
    state.get(id)?.act(action).await.map(Json)
}

/// Pauses between two rounds.
#[utoipa::path(post, path = "/api/experiments/{id}/pause", params(("id" = String, Path)),
    responses((status = 200, body = Landed), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)))]
pub async fn pause(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<Json<Landed>, ApiError> {
    act(&state, &id, Action::Pause).await
}

/// Resumes a paused experiment, or continues an unfinished one (found on disk
/// after a restart, or failed) from its folder.
#[utoipa::path(post, path = "/api/experiments/{id}/resume", params(("id" = String, Path)),
    responses((status = 200, body = Landed), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)))]
pub async fn resume(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<Json<Landed>, ApiError> {
    let e = state.get(&id)?;
    if matches!(e.status(), Status::Interrupted | Status::Failed) {
        let s = Arc::clone(&state);
        let e2 = Arc::clone(&e);
        tokio::task::spawn_blocking(move || s.resume_interrupted(&e2)).await.map_err(ApiError::internal)??;
        let p = e.progress();
        return Ok(Json(Landed { round: p.rounds, step: p.step, status: p.status }));
    }
    e.act(Action::Resume).await.map(Json)
}

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ContinueRequest {
    /// Steps to add to the budget (micro-actions, or experimentations for
    /// episodic bodies): at least 1.
    pub steps: u64,
    /// Continue a finished run paused, to steer it before it moves (default false).
    #[serde(default)]
    pub paused: bool,
}

/// Raises the step budget: a running or paused run goes on longer, and a
/// run that finished its budget is continued from where it ended (replayed
/// to its end from the snapshot it kept, then run on). The extension is in
/// the intervention log, so a replay continues it too; the config keeps
/// the budget the run started with. A run stopped by a person cannot be
/// continued (409).
#[utoipa::path(post, path = "/api/experiments/{id}/continue", params(("id" = String, Path)), request_body = ContinueRequest,
    responses((status = 200, body = Landed), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn continue_run(AxState(state): AxState<AppState>, Path(id): Path<String>, Body(req): Body<ContinueRequest>) -> Result<Json<Landed>, ApiError> {
    let e = state.get(&id)?;
    match e.status() {
        Status::Finished => state.continue_finished(&e, req.steps, req.paused).await.map(Json),
        Status::Stopped => Err(ApiError::conflict(format!("experiment {id} was stopped by a person, not finished by its budget: it cannot be continued"))),
        Status::Interrupted | Status::Failed => Err(ApiError::conflict(format!("experiment {id} is unfinished: resume it first"))),
        _ => {
            babble_engine::run::check_extend(e.progress().budget, req.steps).map_err(|x| ApiError::invalid("steps", x.to_string()))?;
            e.act(Action::Extend { steps: req.steps }).await.map(Json)
        }
    }
}

/// Ends the run now; its folder is finished (regions.json, summary.json).
#[utoipa::path(post, path = "/api/experiments/{id}/stop", params(("id" = String, Path)),
    responses((status = 200, body = Landed), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)))]
pub async fn stop(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<Json<Landed>, ApiError> {
    act(&state, &id, Action::Stop).await
}

#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StepRequest {
    /// Rounds to run before pausing again (default 1): one round is one goal
    /// with its sub-goals, or one motor command.
    pub rounds: Option<u64>,
}

/// Runs N rounds, then pauses. The body may be empty.
#[utoipa::path(post, path = "/api/experiments/{id}/step", params(("id" = String, Path)), request_body = StepRequest,
    responses((status = 200, body = Landed), (status = 422, body = ErrorBody)))]
pub async fn step(AxState(state): AxState<AppState>, Path(id): Path<String>, body: axum::body::Bytes) -> Result<Json<Landed>, ApiError> {
    let req: StepRequest = if body.iter().all(u8::is_ascii_whitespace) { StepRequest::default() } else { super::error::parse(&body)? };
    let rounds = req.rounds.unwrap_or(1);
    if rounds == 0 || rounds > 1_000_000 {
        return Err(ApiError::invalid("rounds", format!("{rounds} must be between 1 and 1000000")));
    }
    act(&state, &id, Action::Step { rounds }).await
}

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SpeedRequest {
    /// Steps per second; null for as fast as possible.
    pub steps_per_s: Option<f64>,
}

/// Caps the pace (steps per second) or lifts the cap.
#[utoipa::path(post, path = "/api/experiments/{id}/speed", params(("id" = String, Path)), request_body = SpeedRequest,
    responses((status = 200, body = Landed), (status = 422, body = ErrorBody)))]
pub async fn speed(AxState(state): AxState<AppState>, Path(id): Path<String>, Body(req): Body<SpeedRequest>) -> Result<Json<Landed>, ApiError> {
    check_speed(req.steps_per_s, "steps_per_s")?;
    act(&state, &id, Action::Speed { steps_per_s: req.steps_per_s }).await
}

/// Live parameters; any subset. p1, p2 and p3 come together and sum to 1.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ParamsPatch {
    pub p1: Option<f64>,
    pub p2: Option<f64>,
    pub p3: Option<f64>,
    /// Samples a leaf holds before it splits.
    pub g_max: Option<usize>,
    /// ζ, the window of the interest (eq. 2).
    pub zeta: Option<usize>,
    /// Candidate cuts per dimension at a split (0: every midpoint).
    pub candidate_cuts: Option<usize>,
    /// Weight of the children's mean competence in the split score (0: the chapter's).
    pub mean_weight: Option<f64>,
    /// IAC: the probability of a random action (ε).
    pub epsilon: Option<f64>,
    /// IAC: exemplars a region holds before it splits (C1).
    pub c1: Option<usize>,
    /// IAC: the delay of the learning progress (τ).
    pub tau: Option<usize>,
    /// IAC: the smoothing window of the mean error (θ).
    pub theta: Option<usize>,
    /// IAC: candidate actions drawn per step.
    pub candidates: Option<usize>,
    /// IAC: whether regions split.
    pub split: Option<bool>,
}

#[derive(Serialize, ToSchema)]
pub struct ParamsChanged {
    /// Where each change landed, in order; empty when nothing changed.
    pub landed: Vec<Landed>,
    #[schema(value_type = Option<Object>)]
    pub modes: Option<ModeProbabilities>,
    #[schema(value_type = Option<Object>)]
    pub regions: Option<RegionParams>,
    #[schema(value_type = Option<Object>)]
    pub iac: Option<IacParams>,
}

/// Changes p1/p2/p3, the region tree's parameters and IAC's from the next
/// round on. Values already in force are answered (`landed` empty) and not logged.
#[utoipa::path(patch, path = "/api/experiments/{id}/params", params(("id" = String, Path)), request_body = ParamsPatch,
    responses((status = 200, body = ParamsChanged), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn params(AxState(state): AxState<AppState>, Path(id): Path<String>, Body(req): Body<ParamsPatch>) -> Result<Json<ParamsChanged>, ApiError> {
    let e = state.get(&id)?;
    let _one_at_a_time = e.retuning.lock().await;
    let now = e.progress();
    let mut check = e.config.clone();
    let mut actions = Vec::new();
    match (req.p1, req.p2, req.p3) {
        (None, None, None) => {}
        (Some(p1), Some(p2), Some(p3)) => {
            if now.modes.is_none() {
                return Err(ApiError::invalid("p1", format!("{} has no p1/p2/p3", e.config.strategy.as_str())));
            }
            check.modes = ModeProbabilities { p1, p2, p3 };
            if now.modes != Some(check.modes) {
                actions.push(Action::Modes { modes: check.modes });
            }
        }
        (p1, p2, _) => {
            let missing = if p1.is_none() {
                "p1"
            } else if p2.is_none() {
                "p2"
            } else {
                "p3"
            };
            return Err(ApiError::invalid(missing, "p1, p2 and p3 are set together (they sum to 1)"));
        }
    }
    let tree_fields = [
        ("g_max", req.g_max.is_some()),
        ("zeta", req.zeta.is_some()),
        ("candidate_cuts", req.candidate_cuts.is_some()),
        ("mean_weight", req.mean_weight.is_some()),
    ];
    let asked = req.p1.is_some() || tree_fields.iter().any(|f| f.1);
    // The first tree field given names the error when there is no tree.
    if let Some(&(field, _)) = tree_fields.iter().find(|(_, given)| *given) {
        let Some(mut r) = now.regions else {
            return Err(ApiError::invalid(field, format!("{} has no region tree", e.config.strategy.as_str())));
        };
        r.g_max = req.g_max.unwrap_or(r.g_max);
        r.zeta = req.zeta.unwrap_or(r.zeta);
        r.candidate_cuts = req.candidate_cuts.unwrap_or(r.candidate_cuts);
        r.mean_weight = req.mean_weight.unwrap_or(r.mean_weight);
        check.regions = r;
        if now.regions != Some(r) {
            actions.push(Action::Regions { params: r });
        }
    }
    let iac_fields = [
        ("epsilon", req.epsilon.is_some()),
        ("c1", req.c1.is_some()),
        ("tau", req.tau.is_some()),
        ("theta", req.theta.is_some()),
        ("candidates", req.candidates.is_some()),
        ("split", req.split.is_some()),
    ];
    if let Some(&(field, _)) = iac_fields.iter().find(|(_, given)| *given) {
        let Some(mut i) = now.iac else {
            return Err(ApiError::invalid(field, format!("{} has no IAC parameters", e.config.strategy.as_str())));
        };
        i.epsilon = req.epsilon.unwrap_or(i.epsilon);
        i.c1 = req.c1.unwrap_or(i.c1);
        i.tau = req.tau.unwrap_or(i.tau);
        i.theta = req.theta.unwrap_or(i.theta);
        i.candidates = req.candidates.unwrap_or(i.candidates);
        i.split = req.split.unwrap_or(i.split);
        check.iac = i;
        if now.iac != Some(i) {
            actions.push(Action::Iac { params: i });
        }
    }
    // Values already in force change nothing: answered, not logged.
    if !asked && !iac_fields.iter().any(|f| f.1) {
        return Err(ApiError::invalid(
            "body",
            "nothing to change: give p1/p2/p3, g_max, zeta, candidate_cuts, mean_weight, or IAC's epsilon, c1, tau, theta, candidates, split",
        ));
    }
    // The request's fields are those of `modes` and `regions`, by their own names.
    check.validate().map_err(|err| {
        let field = match err.field.as_str() {
            "modes" => "p1+p2+p3",
            f => err.below("modes").or_else(|| err.below("regions")).or_else(|| err.below("iac")).unwrap_or(f),
        };
        ApiError::invalid(field, &err.message)
    })?;
    let mut landed = Vec::new();
    for a in actions {
        landed.push(e.act(a).await?);
    }
    let p = e.progress();
    Ok(Json(ParamsChanged { landed, modes: p.modes, regions: p.regions, iac: p.iac }))
}

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GoalsRequest {
    /// Goals in S', attempted next in this order, ahead of the learner's own.
    pub goals: Vec<Vec<f64>>,
    /// Each goal also opens an island of exploration around itself
    /// (SAGG-RIAC, SAGG-Random; under McSAGG-RIAC every social goal plants
    /// a seed, its island).
    #[serde(default)]
    pub island: bool,
}

#[derive(Serialize, ToSchema)]
pub struct GoalsAccepted {
    pub accepted: usize,
    #[serde(flatten)]
    pub landed: Landed,
}

/// Social guidance: goals for the learner to attempt next.
#[utoipa::path(post, path = "/api/experiments/{id}/goals", params(("id" = String, Path)), request_body = GoalsRequest,
    responses((status = 200, body = GoalsAccepted), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn goals(AxState(state): AxState<AppState>, Path(id): Path<String>, Body(req): Body<GoalsRequest>) -> Result<Json<GoalsAccepted>, ApiError> {
    let e = state.get(&id)?;
    if req.goals.is_empty() || req.goals.len() > MAX_GOALS {
        return Err(ApiError::invalid("goals", format!("{} goals; give 1 to {MAX_GOALS}", req.goals.len())));
    }
    for (i, g) in req.goals.iter().enumerate() {
        check_goal(&e.goal_space, g).map_err(|err| ApiError::invalid(format!("goals[{i}]"), err.to_string()))?;
    }
    if req.island && !e.config.strategy.is_goal_babbling() {
        return Err(ApiError::invalid("island", IslandError::Unsupported(e.config.strategy.as_str()).to_string()));
    }
    // The run checks again, queued islands included (a 409 then).
    let open = e.progress().islands.map_or(0, |i| i.len());
    if req.island && open + req.goals.len() > babble_engine::run::MAX_ISLANDS {
        return Err(ApiError::invalid("island", IslandError::TooMany { open, asked: req.goals.len() }.to_string()));
    }
    let accepted = req.goals.len();
    let landed = e.act(Action::Goals { goals: req.goals, island: req.island }).await?;
    Ok(Json(GoalsAccepted { accepted, landed }))
}

/// Social guidance: closes an island of exploration; its goals stop at the
/// next round. The open islands are in the experiment's `islands`.
#[utoipa::path(delete, path = "/api/experiments/{id}/islands/{island}", params(("id" = String, Path), ("island" = u32, Path)),
    responses((status = 200, body = Landed), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn remove_island(AxState(state): AxState<AppState>, Path((id, island)): Path<(String, String)>) -> Result<Json<Landed>, ApiError> {
    let e = state.get(&id)?;
    let island: u32 = island.parse().map_err(|_| ApiError::not_found(format!("no island {island:?}: islands are numbered 0, 1, ...")))?;
    match e.progress().islands {
        None => return Err(ApiError::invalid("island", IslandError::Unsupported(e.config.strategy.as_str()).to_string())),
        Some(open) if !open.iter().any(|i| i.id == island) => return Err(ApiError::not_found(IslandError::Unknown(island).to_string())),
        Some(_) => {}
    }
    Ok(Json(e.act(Action::RemoveIsland { island }).await?))
}

#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DemonstrationsRequest {
    /// Whole commands of the body: postures of the arm (joint angles), the
    /// quadruped's synergies, the playground's actions; done and mimicked
    /// next, in this order.
    pub commands: Option<Vec<Vec<f64>>>,
    /// Or points of the goal space, each turned into a command by the body's
    /// teacher: the posture the arm's inverse kinematics reaches it with, or
    /// the synergy of the quadruped's library whose outcome is nearest.
    pub at: Option<Vec<Vec<f64>>>,
}

#[derive(Serialize, ToSchema)]
pub struct DemonstrationsAccepted {
    pub accepted: usize,
    /// The commands queued (for `at`, the teacher's postures).
    pub commands: Vec<Vec<f64>>,
    #[serde(flatten)]
    pub landed: Landed,
}

/// Social guidance by demonstration: whole commands for the learner to do
/// and mimic next, given as commands or as points the body's teacher (the
/// arm's inverse kinematics, the quadruped's synergy library) solves.
#[utoipa::path(post, path = "/api/experiments/{id}/demonstrations", params(("id" = String, Path)), request_body = DemonstrationsRequest,
    responses((status = 200, body = DemonstrationsAccepted), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn demonstrations(
    AxState(state): AxState<AppState>,
    Path(id): Path<String>,
    Body(req): Body<DemonstrationsRequest>,
) -> Result<Json<DemonstrationsAccepted>, ApiError> {
    let e = state.get(&id)?;
    let c = &e.config;
    let commands = match (req.commands, req.at) {
        (Some(commands), None) => {
            count("commands", commands.len())?;
            let space = c.demonstration_space();
            for (i, command) in commands.iter().enumerate() {
                check_goal(&space, command).map_err(|err| ApiError::invalid(format!("commands[{i}]"), DemonstrationError::Command(err).to_string()))?;
            }
            commands
        }
        (None, Some(points)) => {
            count("at", points.len())?;
            for (i, p) in points.iter().enumerate() {
                check_goal(&e.goal_space, p).map_err(|err| ApiError::invalid(format!("at[{i}]"), err.to_string()))?;
            }
            if c.body == BodyKind::Quadruped { quadruped_lesson(&state, &e, &points)? } else { arm_lesson(c, points).await? }
        }
        _ => return Err(ApiError::invalid("commands", "give either commands or at")),
    };
    let accepted = commands.len();
    let landed = e.act(Action::Demonstrations { commands: commands.clone() }).await?;
    Ok(Json(DemonstrationsAccepted { accepted, commands, landed }))
}

/// The postures the arm's teacher reaches `points` with; arm bodies only.
async fn arm_lesson(c: &babble_engine::Config, points: Vec<Vec<f64>>) -> Result<Vec<Vec<f64>>, ApiError> {
    if !matches!(c.body, BodyKind::Arm | BodyKind::EpisodicArm) {
        return Err(ApiError::invalid("at", "the teachers are the arm's inverse kinematics and the quadruped's synergy library: for this body give commands"));
    }
    // Milliseconds a point for a long arm: off the async workers.
    let arm = babble_engine::body::PlanarArm::new(&c.arm);
    let solved = tokio::task::spawn_blocking(move || points.iter().map(|p| arm_posture(&arm, [p[0], p[1]]).ok_or([p[0], p[1]])).collect::<Vec<_>>())
        .await
        .map_err(|err| ApiError::internal(format!("the teacher failed: {err}")))?;
    let mut postures = Vec::with_capacity(solved.len());
    for (i, posture) in solved.into_iter().enumerate() {
        postures.push(posture.map_err(|[x, y]| ApiError::invalid(format!("at[{i}]"), format!("no posture of the arm reaches ({x}, {y})")))?);
    }
    Ok(postures)
}

/// The synergies the quadruped's teacher gives for `points`: for each, the
/// library's synergy whose outcome is nearest.
fn quadruped_lesson(state: &AppState, e: &Experiment, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, ApiError> {
    let library = state.quadruped_teacher().map_err(|why| ApiError::invalid("at", format!("the quadruped has no teacher: {why}")))?;
    if library.quadruped != e.config.quadruped {
        return Err(ApiError::invalid(
            "at",
            "the teacher's library (assets/teachers/quadruped.toml) was made for another quadruped: make one for this body with `cargo run --release -p babble-engine --example quadruped_library -- --quadruped BODY.toml`",
        ));
    }
    points
        .iter()
        .map(|p| library.best(p, &e.goal_space).map(|(i, _)| library.synergy(i)))
        .collect::<Option<_>>()
        .ok_or_else(|| ApiError::invalid("at", "the teacher's library is empty"))
}

/// `n` demonstrations are between 1 and [`MAX_GOALS`], or `field` is to blame.
fn count(field: &str, n: usize) -> Result<(), ApiError> {
    if n == 0 || n > MAX_GOALS {
        return Err(ApiError::invalid(field, format!("{n} demonstrations; give 1 to {MAX_GOALS}")));
    }
    Ok(())
}

/// The intervention log: every pause, resume, step, speed change, retune and
/// injected goal, with the round and step it landed at.
#[utoipa::path(get, path = "/api/experiments/{id}/events", params(("id" = String, Path)),
    responses((status = 200, body = [Object]), (status = 404, body = ErrorBody)))]
pub async fn events(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<Json<Vec<Intervention>>, ApiError> {
    let e = state.get(&id)?;
    let log = lock(&e.log).clone();
    Ok(Json(log))
}

/// The motion of the last experimentation (the quadruped's gait): the parts
/// (name, half extents in metres) and, every few physics steps, each part's
/// pose (translation; rotation as a quaternion x, y, z, w), world axes x
/// forward, y up, z right. 404 for bodies without one.
#[utoipa::path(get, path = "/api/experiments/{id}/gait", params(("id" = String, Path)),
    responses((status = 200, description = "{parts: [{name, half_extents}], frames: [{time, poses: [[[x, y, z], [qx, qy, qz, qw]]]}]}"),
        (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)))]
pub async fn gait(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let gait = state.get(&id)?.gait().await?;
    Ok(Json(gait).into_response())
}

/// The run folder's files that exist now.
#[utoipa::path(get, path = "/api/experiments/{id}/files", params(("id" = String, Path)),
    responses((status = 200, body = [String]), (status = 404, body = ErrorBody)))]
pub async fn files(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<Json<Vec<String>>, ApiError> {
    let e = state.get(&id)?;
    Ok(Json(RunFolder::new(&e.dir).existing().into_iter().map(str::to_owned).collect()))
}

/// Downloads the run folder as one zip archive, `{id}.zip` holding `{id}/…`:
/// every file but `snapshot.bin` (download that alone), each whole up to the
/// moment it was read, so a running experiment's CSVs parse.
#[utoipa::path(get, path = "/api/experiments/{id}/archive", params(("id" = String, Path)),
    responses((status = 200, description = "a zip archive of the run folder", content_type = "application/zip"), (status = 404, body = ErrorBody)))]
pub async fn archive(AxState(state): AxState<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let e = state.get(&id)?;
    let (tx, rx) = tokio::sync::mpsc::channel::<std::io::Result<Vec<u8>>>(4);
    let (folder, prefix) = (RunFolder::new(&e.dir), id.clone());
    tokio::task::spawn_blocking(move || {
        let out = std::io::BufWriter::with_capacity(1 << 16, ChunkSender(tx.clone()));
        if let Err(err) = folder.write_zip(&prefix, out) {
            // Cut the download short, so that the client sees a failed one
            // rather than a truncated archive; a gone client ends it too.
            let _ = tx.blocking_send(Err(std::io::Error::other(format!("{err:#}"))));
        }
    });
    let body = futures_util::stream::unfold(rx, |mut rx| async move { rx.recv().await.map(|chunk| (chunk, rx)) });
    Ok((
        [(header::CONTENT_TYPE, "application/zip".to_owned()), (header::CONTENT_DISPOSITION, format!("attachment; filename=\"{id}.zip\""))],
        HttpBody::from_stream(body),
    )
        .into_response())
}

/// A writer that hands what it is given to an async body, chunk by chunk; it
/// fails once the receiving end (the client's download) is gone.
struct ChunkSender(tokio::sync::mpsc::Sender<std::io::Result<Vec<u8>>>);

impl std::io::Write for ChunkSender {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.blocking_send(Ok(buf.to_vec())).map_err(|_| std::io::Error::new(std::io::ErrorKind::BrokenPipe, "the download was closed"))?;
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Downloads one file of the run folder (CSV rows are flushed every 2 s while it runs).
#[utoipa::path(get, path = "/api/experiments/{id}/files/{name}", params(("id" = String, Path), ("name" = String, Path)),
    responses((status = 200, description = "the file"), (status = 404, body = ErrorBody)))]
pub async fn file(AxState(state): AxState<AppState>, Path((id, name)): Path<(String, String)>) -> Result<Response, ApiError> {
    let e = state.get(&id)?;
    let Some(name) = run_folder::ALL.iter().find(|f| **f == name) else {
        return Err(ApiError::not_found(format!("`{name}` is not a run-folder file (known: {})", run_folder::ALL.join(", "))));
    };
    let bytes = tokio::fs::read(e.dir.join(name)).await.map_err(|_| ApiError::not_found(format!("{id} has no {name} (yet)")))?;
    let kind = match name.rsplit('.').next() {
        Some("csv") => "text/csv; charset=utf-8",
        Some("json") => "application/json",
        Some("jsonl") => "application/x-ndjson",
        Some("toml") => "application/toml",
        Some("png") => "image/png",
        Some("svg") => "image/svg+xml",
        _ => "application/octet-stream",
    };
    Ok(([(header::CONTENT_TYPE, kind.to_owned()), (header::CONTENT_DISPOSITION, format!("attachment; filename=\"{id}-{name}\""))], HttpBody::from(bytes))
        .into_response())
}
