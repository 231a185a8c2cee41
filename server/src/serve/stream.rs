//! `GET /api/experiments/{id}/stream`: the live view over a WebSocket.
//!
//! The first message is a snapshot; then, at most every 50 ms and only when
//! something changed, a delta. Messages are JSON text:
//!
//! - `{"type": "snapshot", "experiment": {…}, "head": N, "dropped": D,
//!   "events": […], "leaves": […], "pose": […]}`
//! - `{"type": "delta", "head": N, "progress": {…}, "events": […],
//!   "leaves": […] (when they changed), "pose": […]}`
//!
//! `events` are the engine's events (`attempt-finished` of goals, `goal-chosen`
//! of social goals, `region-split`, `evaluation`, and any the engine adds) and
//! the server's own (`intervention`, `status`), in order; `head` is the
//! sequence number after the last. A viewer that falls too far behind is sent
//! a new snapshot (see [`super::live`]). The server pings every 2 s; a viewer
//! that answers nothing for 10 s (a browser answers pings by itself while it
//! reads) is dropped. Neither slows the experiment.

use std::sync::Arc;
use std::time::Duration;

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State as AxState};
use axum::response::Response;

use super::api::info_with;
use super::error::ApiError;
use super::experiment::{Experiment, lock};
use super::live::Update;
use super::state::AppState;

const TICK: Duration = Duration::from_millis(50);
const SEND_TIMEOUT: Duration = Duration::from_secs(10);
const PING_EVERY: Duration = Duration::from_secs(2);
/// A viewer silent this long (no pong, no message) has stopped reading.
const SILENCE: Duration = Duration::from_secs(10);

/// Live snapshot and deltas of one experiment (WebSocket; see the module docs for the messages).
#[utoipa::path(get, path = "/api/experiments/{id}/stream", params(("id" = String, Path)),
    responses((status = 101, description = "WebSocket of JSON messages"), (status = 404, body = super::error::ErrorBody)))]
pub async fn stream(AxState(state): AxState<AppState>, Path(id): Path<String>, ws: WebSocketUpgrade) -> Result<Response, ApiError> {
    let exp = state.get(&id)?;
    let closing = state.closing.subscribe();
    Ok(ws.on_upgrade(move |socket| serve(socket, exp, closing)))
}

struct Cursor {
    seen: Option<u64>,
    version: u64,
    leaves: u64,
}

async fn serve(mut socket: WebSocket, exp: Arc<Experiment>, mut closing: tokio::sync::watch::Receiver<bool>) {
    let mut cursor = Cursor { seen: None, version: 0, leaves: u64::MAX };
    let mut tick = tokio::time::interval(TICK);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let (mut heard, mut pinged) = (tokio::time::Instant::now(), tokio::time::Instant::now());
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            _ = closing.changed() => {
                let _ = socket.send(Message::Close(None)).await;
                return;
            }
            incoming = socket.recv() => match incoming {
                // Viewers have nothing to say but pongs; commands go through the HTTP API.
                Some(Ok(Message::Close(_))) | Some(Err(_)) | None => return,
                Some(Ok(_)) => {
                    heard = tokio::time::Instant::now();
                    continue;
                }
            },
        }
        if heard.elapsed() > SILENCE {
            return;
        }
        if pinged.elapsed() >= PING_EVERY {
            pinged = tokio::time::Instant::now();
            if !matches!(tokio::time::timeout(SEND_TIMEOUT, socket.send(Message::Ping(Vec::new().into()))).await, Ok(Ok(()))) {
                return;
            }
        }
        let Some(text) = next_message(&exp, &mut cursor) else { continue };
        match tokio::time::timeout(SEND_TIMEOUT, socket.send(Message::Text(text.into()))).await {
            Ok(Ok(())) => {}
            _ => return,
        }
    }
}

/// The message a viewer at `cursor` should get now, if any. The lock is held
/// only to clone `Arc`s; the text is built after it is released.
fn next_message(exp: &Experiment, cursor: &mut Cursor) -> Option<String> {
    let (update, progress, head, leaves, pose) = {
        let live = lock(&exp.live);
        if live.version == cursor.version {
            return None;
        }
        cursor.version = live.version;
        let leaves = (cursor.leaves != live.leaves_version).then(|| Arc::clone(&live.leaves));
        cursor.leaves = live.leaves_version;
        (live.update(cursor.seen), live.progress.clone(), live.head(), leaves, Arc::clone(&live.pose))
    };
    let mut out = String::with_capacity(256);
    match update {
        Update::Snapshot { events, head, dropped } => {
            let info = serde_json::to_string(&info_with(exp, progress)).expect("info serialises");
            out.push_str(r#"{"type":"snapshot","experiment":"#);
            out.push_str(&info);
            out.push_str(&format!(r#","head":{head},"dropped":{dropped},"events":"#));
            push_array(&mut out, &events);
            cursor.seen = Some(head);
        }
        update => {
            let (events, head) = match update {
                Update::Delta { events, head } => (events, head),
                _ => (Vec::new(), head),
            };
            out.push_str(&format!(r#"{{"type":"delta","head":{head},"progress":"#));
            out.push_str(&serde_json::to_string(&progress).expect("progress serialises"));
            out.push_str(r#","events":"#);
            push_array(&mut out, &events);
            cursor.seen = Some(head);
        }
    }
    if let Some(leaves) = leaves {
        out.push_str(r#","leaves":"#);
        out.push_str(&leaves);
    }
    out.push_str(r#","pose":"#);
    out.push_str(&pose);
    out.push('}');
    Some(out)
}

fn push_array(out: &mut String, items: &[Arc<str>]) {
    out.push('[');
    for (i, e) in items.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(e);
    }
    out.push(']');
}
