//! `babble serve`: the dashboard server. It hosts many experiments at once,
//! each on its own thread, streams what they do to browsers, and takes
//! people's commands through a JSON API (documented at `/api/openapi.json`).
//! It runs the engine and shows what it reports; it decides nothing about
//! learning itself.
//!
//! - [`state`]: the experiments and settings, in one place;
//! - [`experiment`]: one experiment's thread and how requests reach it;
//! - [`live`]: what an experiment shares with its viewers;
//! - [`api`], [`stream`]: the HTTP handlers and the WebSocket;
//! - [`web`]: the dashboard's files, built into the binary.

pub mod api;
pub mod error;
pub mod experiment;
pub mod live;
pub mod openapi;
pub mod state;
pub mod stream;
pub mod web;

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result};
use axum::Router;
use axum::extract::{DefaultBodyLimit, Request, State as AxState};
use axum::http::{Method, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use clap::Args;

use self::error::ApiError;
use self::state::{AppState, CreateRequest, Settings, State};
use crate::cli::CommonArgs;

/// Request bodies larger than this are refused (413): the largest real one,
/// 100 goals of a 3-D goal space, is a few kilobytes.
pub const BODY_LIMIT: usize = 64 * 1024;

#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Port to listen on (0: any free port; the URL printed says which).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to bind. Anything but loopback requires an access token on
    /// every state-changing request (see --token).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// The access token for state-changing requests (Authorization: Bearer
    /// TOKEN). Default: none on loopback, a random one otherwise (printed).
    #[arg(long)]
    pub token: Option<String>,
    /// Folder of run folders: new experiments write there, and earlier ones
    /// found there are listed (finished) or can be resumed (interrupted).
    #[arg(long, default_value = "runs", value_name = "DIR")]
    pub runs: PathBuf,
    /// Preset of the experiment started at launch.
    #[arg(long, default_value = "arm15-sagg-riac")]
    pub preset: String,
    /// Seed of the experiment started at launch.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Pace cap of the experiment started at launch, in steps per second, so
    /// that people can watch it learn (0: as fast as possible).
    #[arg(long, default_value_t = 2000.0)]
    pub speed: f64,
    /// Start no experiment at launch.
    #[arg(long)]
    pub no_default: bool,
    /// Experiments that may run or be paused at once.
    #[arg(long, default_value_t = 8)]
    pub max_experiments: usize,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// The router, for `main` and for tests that serve it in-process.
pub fn router(state: AppState) -> Router {
    let api = Router::new()
        .route("/health", get(api::health))
        .route("/presets", get(api::presets))
        .route("/openapi.json", get(openapi::document))
        .route("/experiments", get(api::list).post(api::create))
        .route("/experiments/{id}", get(api::get).delete(api::delete))
        .route("/experiments/{id}/pause", post(api::pause))
        .route("/experiments/{id}/resume", post(api::resume))
        .route("/experiments/{id}/stop", post(api::stop))
        .route("/experiments/{id}/step", post(api::step))
        .route("/experiments/{id}/speed", post(api::speed))
        .route("/experiments/{id}/params", axum::routing::patch(api::params))
        .route("/experiments/{id}/goals", post(api::goals))
        .route("/experiments/{id}/events", get(api::events))
        .route("/experiments/{id}/files", get(api::files))
        .route("/experiments/{id}/files/{name}", get(api::file))
        .route("/experiments/{id}/stream", get(stream::stream))
        .fallback(|| async { ApiError::not_found("no such API route (see /api/openapi.json)") });
    Router::new()
        .nest("/api", api)
        .merge(web::routes())
        .layer(middleware::from_fn_with_state(state.clone(), require_token))
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .with_state(state)
}

/// With a token set, every request that changes state must carry it.
async fn require_token(AxState(state): AxState<AppState>, req: Request, next: Next) -> Response {
    let Some(token) = state.settings.token.as_deref() else { return next.run(req).await };
    if matches!(*req.method(), Method::GET | Method::HEAD | Method::OPTIONS) {
        return next.run(req).await;
    }
    let given = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    if given == Some(token) {
        next.run(req).await
    } else {
        ApiError::field(StatusCode::UNAUTHORIZED, "authorization", "this server needs `Authorization: Bearer TOKEN` on changes")
            .into_response()
    }
}

fn random_token() -> String {
    use rand::Rng;
    let mut rng = rand::rng();
    (0..32).map(|_| char::from(b"abcdefghijklmnopqrstuvwxyz0123456789"[rng.random_range(0..36)])).collect()
}

pub fn main(args: ServeArgs) -> Result<()> {
    let assets = crate::assets::locate(args.common.assets.as_deref())?;
    let token = match (&args.token, args.bind.is_loopback()) {
        (Some(t), _) => Some(t.clone()),
        (None, true) => None,
        (None, false) => Some(random_token()),
    };
    std::fs::create_dir_all(&args.runs).with_context(|| format!("creating {}", args.runs.display()))?;
    let state = Arc::new(State::new(Settings {
        assets,
        runs: args.runs.clone(),
        token: token.clone(),
        max_live: args.max_experiments.max(1),
    }));
    let earlier = state.restore()?;
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(SocketAddr::new(args.bind, args.port))
            .await
            .with_context(|| format!("binding {}:{}", args.bind, args.port))?;
        let addr = listener.local_addr()?;
        if !args.no_default {
            let req = CreateRequest {
                preset: args.preset.clone(),
                seed: Some(args.seed),
                overrides: None,
                speed: (args.speed > 0.0).then_some(args.speed),
                paused: false,
            };
            let s = Arc::clone(&state);
            let exp = tokio::task::spawn_blocking(move || s.create(req))
                .await?
                .map_err(|e| anyhow::anyhow!("starting the default experiment: {}", e.body.error))?;
            eprintln!("babble: experiment {} running ({} steps/s cap)", exp.id, args.speed);
        }
        if earlier > 0 {
            eprintln!("babble: {earlier} earlier run(s) found in {}", args.runs.display());
        }
        let host = if args.bind.is_unspecified() { "127.0.0.1".to_owned() } else { args.bind.to_string() };
        let url = format!("http://{host}:{}/", addr.port());
        match &token {
            Some(t) => println!("babble: dashboard at {url}?token={t}"),
            None => println!("babble: dashboard at {url}"),
        }
        let app = router(Arc::clone(&state));
        axum::serve(listener, app).with_graceful_shutdown(shutdown_signal(Arc::clone(&state))).await?;
        anyhow::Ok(())
    })?;
    eprintln!("babble: checkpointing experiments…");
    state.shut_down();
    runtime.shutdown_timeout(std::time::Duration::from_secs(1));
    Ok(())
}

/// Waits for Ctrl-C or SIGTERM, then tells open streams to close (graceful
/// shutdown waits for every connection, and a WebSocket would stay open).
async fn shutdown_signal(state: AppState) {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            s.recv().await;
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! { _ = ctrl_c => {}, _ = term => {} }
    let _ = state.closing.send(true);
}
