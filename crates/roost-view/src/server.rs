//! The web server: the embedded page, and one simulation per WebSocket.
//!
//! Each connection gets its own [`Session`] on its own OS thread (stepping
//! 10,000 robots takes about 1 ms a tick, which must not stall the async
//! runtime that serves the other tabs). The socket task parses and
//! validates client messages and forwards commands over a channel; the
//! thread paces the run and sends frames back through a small bounded
//! channel, so a slow page slows its own simulation rather than piling up
//! frames. Closing the tab closes the channel and ends the thread.
//!
//! Every request passes the [`hosts`](crate::hosts) check first (the
//! `Host` must be on the server's list, a WebSocket `Origin` too), and
//! every response carries [`SECURITY_HEADERS`] and a Content-Security-Policy
//! that lets the page load only its own files and open a WebSocket only to
//! the host it was loaded from. Connections are accepted by
//! `conn` (header-read timeout, connection limit).

use std::net::SocketAddr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode, Uri};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use roost_core::Scenario;

pub use crate::conn::{HEADER_READ_TIMEOUT, MAX_HTTP_CONNECTIONS};
pub use crate::hosts::AllowedHost;

use crate::conn::{self, Table};
use crate::hosts::HostList;
use crate::protocol::{self, Command, HARD_MESSAGE_BYTES, MAX_MESSAGE_BYTES};
use crate::record::Replay;
use crate::session::Session;

/// Most simultaneous simulations (tabs) one server runs.
pub const MAX_SESSIONS: usize = 32;

/// Most open viewers from one client address, so that one client cannot
/// take every slot.
pub const MAX_SESSIONS_PER_ADDRESS: usize = 16;

/// How often the server pings a viewer (a browser answers by itself, even
/// from a background tab).
pub const PING_INTERVAL: Duration = Duration::from_secs(10);

/// A viewer from which nothing arrives for this long (not even the answer
/// to a ping) is closed and frees its slot.
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(30);

/// A frame the client does not take within this long (it stopped reading)
/// closes the viewer.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(10);
/// Commands queued for one simulation at most; a page that sends faster
/// than its simulation applies them gets an error instead of growing the
/// queue.
pub const MAX_QUEUED_COMMANDS: usize = 64;
/// Wall time between frames of a playing run (about 30 frames per second).
pub const FRAME_INTERVAL: Duration = Duration::from_millis(33);
/// Wall time per frame spent stepping at most, leaving the rest of the
/// frame interval for encoding and sending.
pub const STEP_BUDGET: Duration = Duration::from_millis(25);

/// The embedded files: path, content type, body. Nothing else is served.
const ASSETS: &[(&str, &str, &str)] = &[
    (
        "/",
        "text/html; charset=utf-8",
        include_str!("assets/index.html"),
    ),
    (
        "/index.html",
        "text/html; charset=utf-8",
        include_str!("assets/index.html"),
    ),
    (
        "/app.js",
        "text/javascript; charset=utf-8",
        include_str!("assets/app.js"),
    ),
    (
        "/style.css",
        "text/css; charset=utf-8",
        include_str!("assets/style.css"),
    ),
];

/// What each new connection shows.
#[derive(Clone)]
pub enum Source {
    /// A fresh live run of this scenario and seed per connection.
    Live {
        /// The scenario.
        scenario: Box<Scenario>,
        /// The first seed.
        seed: u64,
    },
    /// A recorded run (loaded once, shared read-only by every connection).
    Replay(Arc<Replay>),
}

/// How a server guards itself (the defaults suit `roost view`; tests
/// shorten the timeout).
#[derive(Clone, Debug)]
pub struct Options {
    /// Host names accepted besides the defaults (`--allow-host`); see
    /// [`crate::hosts`].
    pub allow_hosts: Vec<AllowedHost>,
    /// Time a client has to send a complete request head.
    pub header_read_timeout: Duration,
    /// Most plain-HTTP connections open at once.
    pub max_http_connections: usize,
    /// How often a viewer is pinged ([`PING_INTERVAL`]).
    pub ping_interval: Duration,
    /// Silence after which a viewer is closed ([`IDLE_TIMEOUT`]).
    pub idle_timeout: Duration,
    /// Longest wait for a client to take a frame ([`SEND_TIMEOUT`]).
    pub send_timeout: Duration,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            allow_hosts: Vec::new(),
            header_read_timeout: HEADER_READ_TIMEOUT,
            max_http_connections: MAX_HTTP_CONNECTIONS,
            ping_interval: PING_INTERVAL,
            idle_timeout: IDLE_TIMEOUT,
            send_timeout: SEND_TIMEOUT,
        }
    }
}

#[derive(Clone)]
struct AppState {
    source: Source,
    sessions: Arc<AtomicUsize>,
    /// Open viewers per client address.
    per_address: Arc<std::sync::Mutex<std::collections::HashMap<std::net::IpAddr, usize>>>,
    hosts: Arc<HostList>,
    timing: Timing,
}

/// The WebSocket timers of [`Options`].
#[derive(Clone, Copy)]
struct Timing {
    ping: Duration,
    idle: Duration,
    send: Duration,
}

/// A handle on a running server (tests and the CLI).
pub struct Running {
    /// The address it listens on.
    pub addr: SocketAddr,
    /// Simulations alive now (one per open tab).
    pub sessions: Arc<AtomicUsize>,
    /// The `name:port` pairs a request's Host (and a WebSocket's Origin)
    /// may name.
    pub accepted_hosts: Vec<String>,
    connections: Arc<Table>,
}

impl Running {
    /// Plain-HTTP connections open now (WebSockets not counted).
    pub fn http_connections(&self) -> usize {
        self.connections.len()
    }
}

/// Headers on every response, besides the Content-Security-Policy.
pub const SECURITY_HEADERS: &[(&str, &str)] = &[
    ("x-content-type-options", "nosniff"),
    ("referrer-policy", "no-referrer"),
    ("x-frame-options", "DENY"),
    ("cross-origin-resource-policy", "same-origin"),
    ("cache-control", "no-store"),
];

/// The Content-Security-Policy of a response to a request for `host` (an
/// accepted `name:port`): the page's own script, style and images only
/// (the favicon is a `data:` URL), no inline script, no framing, and a
/// WebSocket only back to `host`. Refusals (no accepted host) allow
/// nothing.
fn content_security_policy(host: Option<&str>) -> String {
    match host {
        Some(h) => format!(
            "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; \
             connect-src 'self' ws://{h} wss://{h}; object-src 'none'; base-uri 'none'; \
             form-action 'none'; frame-ancestors 'none'"
        ),
        None => "default-src 'none'; frame-ancestors 'none'".to_string(),
    }
}

fn secure(response: &mut Response, host: Option<&str>) {
    let headers = response.headers_mut();
    for (name, value) in SECURITY_HEADERS {
        headers.insert(*name, HeaderValue::from_static(value));
    }
    if let Ok(csp) = HeaderValue::from_str(&content_security_policy(host)) {
        headers.insert(header::CONTENT_SECURITY_POLICY, csp);
    }
}

/// Refuses requests whose Host is not on the list (DNS rebinding), and
/// adds the security headers to every response.
async fn guard(State(app): State<AppState>, request: Request, next: Next) -> Response {
    let Some(host) = app.hosts.check_request(request.headers(), request.uri()) else {
        let mut refused = (
            StatusCode::FORBIDDEN,
            [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
            "refused: the Host header does not name this viewer \
             (roost view --allow-host adds names)\n",
        )
            .into_response();
        secure(&mut refused, None);
        return refused;
    };
    let mut response = next.run(request).await;
    secure(&mut response, Some(&host));
    response
}

/// The router: the embedded files, `/ws`, and 404 for everything else,
/// all behind the Host check.
fn router(state: AppState) -> Router {
    Router::new()
        .route("/ws", get(ws_upgrade))
        .fallback(get(asset))
        .layer(axum::middleware::from_fn_with_state(state.clone(), guard))
        .with_state(state)
}

/// Serves on `listener` with the default [`Options`] until the runtime
/// ends.
pub async fn serve(listener: tokio::net::TcpListener, source: Source) -> std::io::Result<Running> {
    serve_with(listener, source, Options::default()).await
}

/// Serves on `listener` until the runtime ends.
pub async fn serve_with(
    listener: tokio::net::TcpListener,
    source: Source,
    options: Options,
) -> std::io::Result<Running> {
    let addr = listener.local_addr()?;
    let sessions = Arc::new(AtomicUsize::new(0));
    let hosts = HostList::new(addr, &options.allow_hosts);
    let accepted_hosts = hosts.names().to_vec();
    let app = router(AppState {
        source,
        sessions: sessions.clone(),
        per_address: Arc::default(),
        hosts: Arc::new(hosts),
        timing: Timing {
            ping: options.ping_interval,
            idle: options.idle_timeout,
            send: options.send_timeout,
        },
    });
    let connections = Arc::new(Table::new(options.max_http_connections));
    tokio::spawn(conn::accept_loop(
        listener,
        app,
        connections.clone(),
        options.header_read_timeout,
    ));
    Ok(Running {
        addr,
        sessions,
        accepted_hosts,
        connections,
    })
}

/// Binds `bind`, calls `on_ready` with the running server, and serves
/// until Ctrl-C. Owns its tokio runtime, so callers need none.
pub fn run_blocking(
    bind: SocketAddr,
    source: Source,
    options: Options,
    on_ready: impl FnOnce(&Running),
) -> std::io::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(bind).await?;
        let running = serve_with(listener, source, options).await?;
        on_ready(&running);
        let _ = tokio::signal::ctrl_c().await;
        Ok(())
    })
}

async fn asset(uri: Uri) -> Response {
    // Exact match against the embedded table: no filesystem, so no path
    // can reach outside it however it is encoded.
    match ASSETS.iter().find(|(path, _, _)| *path == uri.path()) {
        // The security headers are added by `guard`.
        Some((_, mime, body)) => ([(header::CONTENT_TYPE, *mime)], *body).into_response(),
        None => (StatusCode::NOT_FOUND, "not found\n").into_response(),
    }
}

async fn ws_upgrade(
    ws: WebSocketUpgrade,
    headers: HeaderMap,
    client: Option<axum::Extension<conn::ClientAddr>>,
    State(app): State<AppState>,
) -> Response {
    let client = client.map(|c| c.0 .0);
    // A page from another origin must not drive a simulation: its Origin
    // must be an accepted host, not merely equal to the request's Host
    // (which a rebound name also satisfies).
    if !app.hosts.check_origin(&headers) {
        return (StatusCode::FORBIDDEN, "cross-origin WebSocket refused\n").into_response();
    }
    ws.max_message_size(HARD_MESSAGE_BYTES)
        .max_frame_size(HARD_MESSAGE_BYTES)
        .on_upgrade(move |socket| connection(socket, app, client))
}

/// A message from the simulation thread to the socket.
enum Out {
    Text(String),
    Binary(Vec<u8>),
}

fn error_json(message: &str) -> String {
    serde_json::json!({"type": "error", "message": message}).to_string()
}

/// The close frame that answers a receive error: each kind of refusal
/// with its own code and reason (RFC 6455 §7.4.1). `None` where the
/// connection is already gone (I/O errors, closed sockets).
fn close_frame_for(e: axum::Error) -> Option<CloseFrame> {
    use tungstenite::error::Error as WsError;
    let (code, reason) = match *e.into_inner().downcast::<WsError>().ok()? {
        WsError::Capacity(_) => (
            1009,
            format!("message refused: at most {MAX_MESSAGE_BYTES} bytes"),
        ),
        WsError::Utf8(_) => (1007, "messages must be UTF-8 JSON".to_string()),
        WsError::Protocol(p) => (1002, format!("protocol error: {p}")),
        WsError::AttackAttempt => (1008, "protocol error: attack attempt".to_string()),
        _ => return None,
    };
    Some(CloseFrame {
        code,
        reason: truncate_reason(reason).into(),
    })
}

/// A close reason fits in a control frame: at most 123 bytes of UTF-8.
fn truncate_reason(mut reason: String) -> String {
    const MAX: usize = 123;
    if reason.len() > MAX {
        let mut end = MAX;
        while !reason.is_char_boundary(end) {
            end -= 1;
        }
        reason.truncate(end);
    }
    reason
}

/// Decrements the session counts however the thread ends (panics
/// included).
struct SessionGuard {
    sessions: Arc<AtomicUsize>,
    per_address: Arc<std::sync::Mutex<std::collections::HashMap<std::net::IpAddr, usize>>>,
    client: Option<std::net::IpAddr>,
}

impl Drop for SessionGuard {
    fn drop(&mut self) {
        self.sessions.fetch_sub(1, Ordering::SeqCst);
        if let Some(ip) = self.client {
            let mut map = self.per_address.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(n) = map.get_mut(&ip) {
                *n = n.saturating_sub(1);
                if *n == 0 {
                    map.remove(&ip);
                }
            }
        }
    }
}

async fn connection(mut socket: WebSocket, app: AppState, client: Option<std::net::IpAddr>) {
    let previous = app.sessions.fetch_add(1, Ordering::SeqCst);
    let from_client = client.map_or(0, |ip| {
        let mut map = app.per_address.lock().unwrap_or_else(|e| e.into_inner());
        let n = map.entry(ip).or_insert(0);
        *n += 1;
        *n
    });
    let guard = SessionGuard {
        sessions: app.sessions.clone(),
        per_address: app.per_address.clone(),
        client,
    };
    let refusal = if previous >= MAX_SESSIONS {
        Some(format!("too many open viewers: at most {MAX_SESSIONS}"))
    } else if from_client > MAX_SESSIONS_PER_ADDRESS {
        Some(format!(
            "too many open viewers from this address: at most {MAX_SESSIONS_PER_ADDRESS}"
        ))
    } else {
        None
    };
    if let Some(why) = refusal {
        let _ = socket.send(Message::Text(error_json(&why).into())).await;
        let _ = socket.send(Message::Close(None)).await;
        return;
    }
    let session = match &app.source {
        Source::Live { scenario, seed } => Session::live((**scenario).clone(), *seed),
        Source::Replay(replay) => Ok(Session::replay(replay.clone())),
    };
    let session = match session {
        Ok(s) => s,
        Err(e) => {
            let _ = socket.send(Message::Text(error_json(&e).into())).await;
            return;
        }
    };
    let (cmd_tx, cmd_rx) = mpsc::sync_channel::<Command>(MAX_QUEUED_COMMANDS);
    let (out_tx, mut out_rx) = tokio::sync::mpsc::channel::<Out>(4);
    let spawned = std::thread::Builder::new()
        .name("roost-view-session".into())
        .spawn(move || {
            let _guard = guard;
            simulate(session, cmd_rx, out_tx);
        });
    if spawned.is_err() {
        let _ = socket
            .send(Message::Text(
                error_json("cannot start a simulation thread").into(),
            ))
            .await;
        return;
    }
    let timing = app.timing;
    let mut ping = tokio::time::interval(timing.ping);
    ping.reset();
    let mut heard = tokio::time::Instant::now();
    loop {
        let idle = tokio::time::sleep_until(heard + timing.idle);
        tokio::select! {
            msg = socket.recv() => {
                heard = tokio::time::Instant::now();
                match msg {
                Some(Ok(Message::Text(text))) => match protocol::parse(text.as_str()) {
                    Ok(cmd) => match cmd_tx.try_send(cmd) {
                        Ok(()) => {}
                        Err(mpsc::TrySendError::Full(_)) => {
                            let e = format!("command dropped: more than {MAX_QUEUED_COMMANDS} waiting");
                            if send(&mut socket, Message::Text(error_json(&e).into()), timing).await.is_err() {
                                break;
                            }
                        }
                        Err(mpsc::TrySendError::Disconnected(_)) => break,
                    },
                    Err(e) => {
                        if send(&mut socket, Message::Text(error_json(&e.0).into()), timing).await.is_err() {
                            break;
                        }
                    }
                },
                Some(Ok(Message::Binary(b))) => {
                    let e = format!("binary message of {} bytes refused: commands are JSON text", b.len());
                    if send(&mut socket, Message::Text(error_json(&e).into()), timing).await.is_err() {
                        break;
                    }
                }
                Some(Ok(Message::Ping(_) | Message::Pong(_))) => {}
                Some(Ok(Message::Close(_))) | None => break,
                Some(Err(e)) => {
                    // Frames the WebSocket layer refuses end the connection:
                    // say why where the socket still allows it.
                    if let Some(close) = close_frame_for(e) {
                        let _ = send(&mut socket, Message::Close(Some(close)), timing).await;
                    }
                    break;
                }
            }},
            out = out_rx.recv() => {
                let message = match out {
                    Some(Out::Text(t)) => Message::Text(t.into()),
                    Some(Out::Binary(b)) => Message::Binary(b.into()),
                    None => break,
                };
                if send(&mut socket, message, timing).await.is_err() {
                    break;
                }
            }
            _ = ping.tick() => {
                if send(&mut socket, Message::Ping(Vec::new().into()), timing).await.is_err() {
                    break;
                }
            }
            () = idle => {
                // Nothing, not even a pong, for the whole timeout: the slot
                // goes to the next viewer.
                let close = CloseFrame {
                    code: 1001,
                    reason: "closed: nothing heard from this viewer for too long".into(),
                };
                let _ = send(&mut socket, Message::Close(Some(close)), timing).await;
                break;
            }
        }
    }
    // Dropping cmd_tx (here) ends the simulation thread at its next wait.
}

/// Sends `m`, or fails when the client does not take it within the send
/// timeout (it stopped reading: its slot must not be held for ever).
async fn send(socket: &mut WebSocket, m: Message, timing: Timing) -> Result<(), ()> {
    match tokio::time::timeout(timing.send, socket.send(m)).await {
        Ok(Ok(())) => Ok(()),
        _ => Err(()),
    }
}

/// The simulation thread of one connection.
fn simulate(
    mut session: Session,
    commands: mpsc::Receiver<Command>,
    out: tokio::sync::mpsc::Sender<Out>,
) {
    let send = |o: Out| out.blocking_send(o).is_ok();
    let hello = |s: &mut Session| -> bool {
        if !send(Out::Text(s.describe())) {
            return false;
        }
        if let Some(series) = s.series() {
            if !send(Out::Text(series)) {
                return false;
            }
        }
        send(Out::Binary(s.frame()))
    };
    if !hello(&mut session) {
        return;
    }
    let mut last = Instant::now();
    loop {
        let deadline = last + FRAME_INTERVAL;
        // Wait for commands until the next frame is due (paused sessions
        // still wake, cheaply, to send frames after commands).
        loop {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            match commands.recv_timeout(deadline - now) {
                Ok(cmd) => match session.apply(cmd) {
                    Ok(true) => {
                        if !hello(&mut session) {
                            return;
                        }
                    }
                    Ok(false) => {}
                    Err(e) => {
                        if !send(Out::Text(error_json(&e))) {
                            return;
                        }
                    }
                },
                Err(mpsc::RecvTimeoutError::Timeout) => break,
                Err(mpsc::RecvTimeoutError::Disconnected) => return,
            }
        }
        let now = Instant::now();
        let dt = now - last;
        last = now;
        if session.advance(dt.min(Duration::from_millis(250)), STEP_BUDGET)
            && !send(Out::Binary(session.frame()))
        {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_reasons_fit_a_control_frame() {
        let long = "é".repeat(100);
        let r = truncate_reason(long);
        assert!(r.len() <= 123 && r.chars().all(|c| c == 'é'));
        assert_eq!(truncate_reason("short".into()), "short");
    }

    #[test]
    fn the_policy_names_only_the_page_host() {
        let csp = content_security_policy(Some("localhost:5000"));
        assert!(csp.starts_with("default-src 'self';"));
        assert!(csp.contains("connect-src 'self' ws://localhost:5000 wss://localhost:5000;"));
        assert!(!csp.contains("unsafe"));
        assert!(HeaderValue::from_str(&csp).is_ok());
    }

    #[test]
    fn the_page_needs_no_inline_script_or_style() {
        // The policy forbids inline script and style: the embedded page
        // must load everything from files.
        let html = include_str!("assets/index.html");
        for (k, _) in html.match_indices("<script") {
            assert!(
                html[k..].starts_with("<script src=\"/"),
                "inline script at {k}"
            );
        }
        assert!(!html.contains("<style") && !html.contains(" style="));
        assert!(!html.contains("javascript:"));
        let lower = html.to_ascii_lowercase();
        for attr in [
            " onclick=",
            " onload=",
            " oninput=",
            " onchange=",
            " onerror=",
        ] {
            assert!(!lower.contains(attr), "{attr}");
        }
        let js = include_str!("assets/app.js");
        assert!(!js.contains("eval(") && !js.contains("new Function"));
    }
}
