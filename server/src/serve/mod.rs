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
//! - [`history`]: what the dashboard draws of runs found on disk;
//! - [`web`]: the dashboard's files, built into the binary.

pub mod api;
pub mod error;
pub mod experiment;
pub mod history;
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

/// A body over [`BODY_LIMIT`] but under this is still read to its end
/// before the 413 goes out, so that the client gets the answer (see
/// [`read_body`]); a larger one is cut off.
const DRAIN_LIMIT: usize = 1024 * 1024;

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
    /// Stream every experiment's recording to this Rerun viewer (or gRPC
    /// proxy) as well as to its file, e.g. rerun+http://127.0.0.1:9876/proxy
    /// (start the viewer first: `rerun`).
    #[arg(long, value_name = "URL", conflicts_with_all = ["rerun_serve", "rerun_web"])]
    pub rerun_connect: Option<String>,
    /// Serve the recordings live over gRPC on 127.0.0.1:--rerun-port, for
    /// `rerun --connect rerun+http://127.0.0.1:PORT/proxy`.
    #[arg(long)]
    pub rerun_serve: bool,
    #[arg(long, default_value_t = 9876)]
    pub rerun_port: u16,
    /// Also serve Rerun's web viewer on 127.0.0.1:--rerun-web-port, connected
    /// to the recordings and linked from the dashboard (implies --rerun-serve).
    #[arg(long)]
    pub rerun_web: bool,
    #[arg(long, default_value_t = 9090)]
    pub rerun_web_port: u16,
    /// Also accept requests addressed to this host name (a reverse proxy's,
    /// say); loopback names and the bound address are always accepted.
    #[arg(long, value_name = "NAME")]
    pub allow_host: Vec<String>,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// The host names a server accepts requests for.
#[derive(Clone, Debug, Default)]
pub struct Hosts {
    names: Vec<String>,
    /// Bound to every address (0.0.0.0 or ::): any name reaches it, and its token guards it.
    any: bool,
}

impl Hosts {
    pub fn new(bind: IpAddr, extra: &[String]) -> Self {
        let mut names: Vec<String> = ["localhost", "127.0.0.1", "[::1]"].map(String::from).to_vec();
        names.push(match bind {
            IpAddr::V6(a) => format!("[{a}]"),
            IpAddr::V4(a) => a.to_string(),
        });
        names.extend(extra.iter().map(|h| h.to_ascii_lowercase()));
        Self { names, any: bind.is_unspecified() }
    }

    pub fn allows(&self, host: &str) -> bool {
        self.any || self.names.iter().any(|n| n.eq_ignore_ascii_case(host))
    }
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
        .route("/experiments/{id}/continue", post(api::continue_run))
        .route("/experiments/{id}/step", post(api::step))
        .route("/experiments/{id}/speed", post(api::speed))
        .route("/experiments/{id}/params", axum::routing::patch(api::params))
        .route("/experiments/{id}/goals", post(api::goals))
        .route("/experiments/{id}/islands/{island}", axum::routing::delete(api::remove_island))
        .route("/experiments/{id}/demonstrations", post(api::demonstrations))
        .route("/experiments/{id}/events", get(api::events))
        .route("/experiments/{id}/gait", get(api::gait))
        .route("/experiments/{id}/files", get(api::files))
        .route("/experiments/{id}/archive", get(api::archive))
        .route("/experiments/{id}/files/{name}", get(api::file))
        .route("/experiments/{id}/stream", get(stream::stream))
        .fallback(|| async { ApiError::not_found("no such API route (see /api/openapi.json)") });
    Router::new()
        .nest("/api", api)
        .merge(web::routes())
        .layer(middleware::from_fn_with_state(state.clone(), require_token))
        .layer(middleware::from_fn_with_state(state.clone(), same_site))
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .layer(middleware::from_fn(read_body))
        .with_state(state)
}

/// Reads every request's body to its end before anything answers it. A
/// connection answered while part of its body is still unread is closed
/// with bytes pending, and the kernel then resets it: the client loses the
/// answer it is reading (a download asked for with a body, a refusal of a
/// body that came in a second packet).
async fn read_body(req: Request, next: Next) -> Response {
    let (parts, body) = req.into_parts();
    let declared = parts.headers.get(header::CONTENT_LENGTH).and_then(|v| v.to_str().ok()?.parse::<u64>().ok());
    let too_large = || ApiError::new(StatusCode::PAYLOAD_TOO_LARGE, format!("request body too large: the limit is {BODY_LIMIT} bytes")).into_response();
    if declared.is_some_and(|n| n > DRAIN_LIMIT as u64) {
        return too_large();
    }
    match axum::body::to_bytes(body, DRAIN_LIMIT).await {
        Ok(bytes) if bytes.len() <= BODY_LIMIT => next.run(Request::from_parts(parts, axum::body::Body::from(bytes))).await,
        Ok(_) => too_large(),
        // Only a chunked body can pass the drain limit unannounced.
        Err(_) if declared.is_none() => too_large(),
        Err(e) => ApiError::new(StatusCode::BAD_REQUEST, format!("the request body could not be read: {e}")).into_response(),
    }
}

/// Whether `req` changes state: everything but reads.
fn mutates(req: &Request) -> bool {
    !matches!(*req.method(), Method::GET | Method::HEAD | Method::OPTIONS)
}

/// The host part of a `Host` header or an origin's authority (`[::1]:8080` → `[::1]`).
fn host_name(authority: &str) -> &str {
    match authority.rfind(':') {
        Some(i) if !authority[i..].contains(']') => &authority[..i],
        _ => authority,
    }
}

/// Refuses what another site could make a browser send: a request whose
/// `Host` is not a name this server is reached by (DNS rebinding), a
/// mutation or a stream from a foreign `Origin`, and a mutation whose body
/// is not JSON (a form or a `text/plain` fetch needs no preflight).
async fn same_site(AxState(state): AxState<AppState>, req: Request, next: Next) -> Response {
    let host = req.headers().get(header::HOST).and_then(|v| v.to_str().ok()).unwrap_or("");
    if !host.is_empty() && !state.settings.hosts.allows(host_name(host)) {
        let h = host_name(host);
        let error = format!("Host `{h}` is not a name of this server (start it with --allow-host {h} to accept it)");
        return ApiError::field(StatusCode::MISDIRECTED_REQUEST, "host", error).into_response();
    }
    let stream = req.uri().path().ends_with("/stream");
    if mutates(&req) || stream {
        // Same origin only: the dashboard's own page, served from this Host.
        let origin = req.headers().get(header::ORIGIN).and_then(|v| v.to_str().ok());
        if let Some(o) = origin
            && !o.strip_prefix("http://").is_some_and(|authority| authority.eq_ignore_ascii_case(host))
        {
            return ApiError::field(StatusCode::FORBIDDEN, "origin", format!("requests from {o} are not accepted")).into_response();
        }
    }
    if mutates(&req) {
        let json = req
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|t| t.split(';').next().is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json")));
        let empty = req.headers().get(header::CONTENT_LENGTH).is_some_and(|v| v == "0")
            || (req.headers().get(header::CONTENT_LENGTH).is_none() && req.headers().get(header::TRANSFER_ENCODING).is_none());
        let typed = req.headers().contains_key(header::CONTENT_TYPE);
        if !json && (typed || !empty) {
            return ApiError::field(StatusCode::UNSUPPORTED_MEDIA_TYPE, "content-type", "changes take a JSON body: send `Content-Type: application/json`")
                .into_response();
        }
    }
    next.run(req).await
}

/// With a token set, every request that changes state must carry it, and
/// with a non-loopback bind so must every read of run data (`Authorization:
/// Bearer TOKEN`, or `?token=TOKEN` where a header cannot be set: the
/// WebSocket, a download link).
async fn require_token(AxState(state): AxState<AppState>, req: Request, next: Next) -> Response {
    let Some(token) = state.settings.token.as_deref() else { return next.run(req).await };
    let path = req.uri().path();
    let open = matches!(path, "/api/health" | "/api/openapi.json" | "/api/presets") || !path.starts_with("/api/");
    if !mutates(&req) && (open || !state.settings.guard_reads) {
        return next.run(req).await;
    }
    let header_token = req.headers().get(header::AUTHORIZATION).and_then(|v| v.to_str().ok()).and_then(|v| v.strip_prefix("Bearer "));
    let query_token = req.uri().query().and_then(|q| q.split('&').find_map(|kv| kv.strip_prefix("token=")));
    if header_token == Some(token) || query_token == Some(token) {
        next.run(req).await
    } else {
        let what = if mutates(&req) { "changes" } else { "run data" };
        ApiError::field(StatusCode::UNAUTHORIZED, "authorization", format!("this server needs `Authorization: Bearer TOKEN` on {what}")).into_response()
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
    let _lock = lock_runs(&args.runs)?;
    let rerun = Rerun::start(&args)?;
    let state = Arc::new(State::new(Settings {
        assets,
        runs: args.runs.clone(),
        token: token.clone(),
        max_live: args.max_experiments.max(1),
        rerun: crate::recording::Sinks { connect: rerun.proxy.clone() },
        rerun_viewer: rerun.viewer_url.clone(),
        hosts: Hosts::new(args.bind, &args.allow_host),
        guard_reads: !args.bind.is_loopback(),
    }));
    let earlier = state.restore()?;
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    runtime.block_on(async {
        let listener =
            tokio::net::TcpListener::bind(SocketAddr::new(args.bind, args.port)).await.with_context(|| format!("binding {}:{}", args.bind, args.port))?;
        let addr = listener.local_addr()?;
        let default_id = format!("{}-s{}", args.preset, args.seed);
        let earlier_default = state.get(&default_id).ok();
        if let Some(exp) = earlier_default.filter(|_| !args.no_default) {
            // A restart goes on with the default experiment rather than add another.
            if exp.status() == self::live::Status::Interrupted {
                let s = Arc::clone(&state);
                let e = Arc::clone(&exp);
                tokio::task::spawn_blocking(move || s.resume_interrupted(&e))
                    .await?
                    .map_err(|e| anyhow::anyhow!("resuming the default experiment: {}", e.body.error))?;
                eprintln!("babble: experiment {} resumed", exp.id);
            } else {
                eprintln!("babble: experiment {} is {:?}, as it was left", exp.id, exp.status());
            }
        } else if !args.no_default {
            let req = CreateRequest {
                preset: args.preset.clone(),
                seed: Some(args.seed),
                overrides: None,
                speed: (args.speed > 0.0).then_some(args.speed),
                paused: false,
            };
            let s = Arc::clone(&state);
            let exp =
                tokio::task::spawn_blocking(move || s.create(req)).await?.map_err(|e| anyhow::anyhow!("starting the default experiment: {}", e.body.error))?;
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
        if let Some(p) = rerun.proxy.as_ref().filter(|_| args.rerun_connect.is_none()) {
            eprintln!("babble: recordings served live at {p} (rerun --connect {p})");
        }
        if let Some(v) = &rerun.viewer_url {
            eprintln!("babble: Rerun web viewer at {v}");
        }
        let app = router(Arc::clone(&state));
        axum::serve(listener, app).with_graceful_shutdown(shutdown_signal(Arc::clone(&state))).await?;
        anyhow::Ok(())
    })?;
    eprintln!("babble: checkpointing experiments…");
    state.shut_down();
    drop(rerun);
    runtime.shutdown_timeout(std::time::Duration::from_secs(1));
    Ok(())
}

/// Holds the runs folder for this server: a second server on the same
/// folder would resume the same runs and write the same files.
fn lock_runs(runs: &std::path::Path) -> Result<std::fs::File> {
    let path = runs.join(".babble-serve.lock");
    let mut file =
        std::fs::OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).with_context(|| format!("opening {}", path.display()))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = std::fs::read_to_string(&path).unwrap_or_default();
            let holder = holder.trim();
            anyhow::bail!(
                "{} is in use by another babble serve{}; stop it, or give this one another --runs folder",
                runs.display(),
                if holder.is_empty() { String::new() } else { format!(" (pid {holder})") }
            );
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(e).with_context(|| format!("locking {}", path.display())),
    }
    use std::io::{Seek, Write};
    file.set_len(0)?;
    file.seek(std::io::SeekFrom::Start(0))?;
    writeln!(file, "{}", std::process::id())?;
    file.flush()?;
    Ok(file)
}

/// The Rerun side of the server: a gRPC proxy the experiments' recordings
/// stream into (kept alive by `hub`) and the web viewer connected to it.
struct Rerun {
    proxy: Option<String>,
    viewer_url: Option<String>,
    _hub: Option<rerun::grpc_server::GrpcServerSink>,
    _viewer: Option<Box<dyn std::any::Any>>,
}

impl Rerun {
    fn start(args: &ServeArgs) -> Result<Self> {
        if !(args.rerun_serve || args.rerun_web) {
            return Ok(Self { proxy: args.rerun_connect.clone(), viewer_url: None, _hub: None, _viewer: None });
        }
        // Loopback only: the gRPC proxy and the viewer have no access token.
        let options = rerun::ServerOptions { memory_limit: rerun::MemoryLimit::from_bytes(512 << 20), ..Default::default() };
        // The proxy alone, with no recording of its own: a viewer lists only the experiments'.
        let hub = rerun::grpc_server::GrpcServerSink::new("127.0.0.1", args.rerun_port, options)
            .with_context(|| format!("serving Rerun gRPC on 127.0.0.1:{}", args.rerun_port))?;
        let proxy = format!("rerun+http://127.0.0.1:{}/proxy", args.rerun_port);
        let (viewer_url, viewer) = if args.rerun_web {
            let server = rerun::serve_web_viewer(rerun::web_viewer::WebViewerConfig {
                bind_ip: "127.0.0.1".to_owned(),
                web_port: args.rerun_web_port.into(),
                connect_to: vec![proxy.clone()],
                open_browser: false,
                ..Default::default()
            })
            .with_context(|| format!("serving Rerun's web viewer on 127.0.0.1:{}", args.rerun_web_port))?;
            let url = format!("{}?url={}", server.server_url(), percent_encode(&proxy));
            (Some(url), Some(Box::new(server) as Box<dyn std::any::Any>))
        } else {
            (None, None)
        };
        Ok(Self { proxy: Some(proxy), viewer_url, _hub: Some(hub), _viewer: viewer })
    }
}

fn percent_encode(s: &str) -> String {
    s.bytes().map(|b| if b.is_ascii_alphanumeric() { (b as char).to_string() } else { format!("%{b:02X}") }).collect()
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
