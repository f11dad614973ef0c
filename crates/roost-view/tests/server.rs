//! The viewer server in-process on a free port: static files, path
//! traversal, and the WebSocket protocol (malformed, oversized and
//! out-of-bound messages, several tabs, replay).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use roost_core::{Experiment, Profile, Scenario};
use roost_view::frame::{header_len, Header};
use roost_view::record::{Recorder, Replay};
use roost_view::server::{serve, serve_with, Options, Running, Source};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

fn scenario(n: u32) -> Scenario {
    Scenario::preset(Experiment::I, n, 0.0, Profile::Paper).unwrap()
}

async fn start(source: Source) -> Running {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    serve(listener, source).await.unwrap()
}

async fn live(n: u32) -> Running {
    start(Source::Live {
        scenario: Box::new(scenario(n)),
        seed: 1,
    })
    .await
}

/// A raw HTTP/1.1 request, so that the path reaches the server unnormalised.
async fn http_status(addr: std::net::SocketAddr, path: &str) -> (u16, String) {
    http_raw(addr, &format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n")).await
}

/// Sends `head` (request line and headers, without the blank line) with
/// `Connection: close`; the status and the whole response.
async fn http_raw(addr: std::net::SocketAddr, head: &str) -> (u16, String) {
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    let req = format!("{head}Connection: close\r\n\r\n");
    s.write_all(req.as_bytes()).await.unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).await.unwrap();
    let text = String::from_utf8_lossy(&out).to_string();
    let status = text.split(' ').nth(1).unwrap().parse().unwrap();
    (status, text)
}

async fn connect(addr: std::net::SocketAddr) -> Ws {
    tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
        .await
        .unwrap()
        .0
}

async fn next(ws: &mut Ws) -> Message {
    tokio::time::timeout(Duration::from_secs(10), ws.next())
        .await
        .expect("a message within 10 s")
        .expect("the connection is open")
        .expect("a valid message")
}

/// The next text message of type `kind`, skipping frames.
async fn text_of(ws: &mut Ws, kind: &str) -> serde_json::Value {
    loop {
        if let Message::Text(t) = next(ws).await {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            if v["type"] == kind {
                return v;
            }
        }
    }
}

async fn frame(ws: &mut Ws) -> (Header, usize) {
    loop {
        if let Message::Binary(b) = next(ws).await {
            return (Header::read(&b).expect("a frame of this version"), b.len());
        }
    }
}

async fn send(ws: &mut Ws, text: &str) {
    ws.send(Message::Text(text.into())).await.unwrap();
}

async fn error(ws: &mut Ws) -> String {
    text_of(ws, "error").await["message"]
        .as_str()
        .unwrap()
        .to_string()
}

#[tokio::test]
async fn serves_only_the_embedded_files() {
    let server = live(20).await;
    let (status, body) = http_status(server.addr, "/").await;
    assert_eq!(status, 200);
    assert!(body.contains("text/html") && body.contains("<canvas id=\"arena\""));
    assert_eq!(http_status(server.addr, "/app.js").await.0, 200);
    assert_eq!(http_status(server.addr, "/style.css").await.0, 200);
    for path in [
        "/../Cargo.toml",
        "/%2e%2e/etc/passwd",
        "/%2e%2e%2f%2e%2e%2fetc%2fpasswd",
        "/..%2fCargo.toml",
        "/src/lib.rs",
        "/assets/app.js",
        "//etc/passwd",
        "/app.js/..",
    ] {
        let (status, body) = http_status(server.addr, path).await;
        assert_eq!(status, 404, "{path}: {body}");
        assert!(
            !body.contains("[package]") && !body.contains("root:"),
            "{path}"
        );
    }
}

#[tokio::test]
async fn a_session_streams_frames_and_answers_bad_messages() {
    let server = live(20).await;
    let mut ws = connect(server.addr).await;
    let hello = text_of(&mut ws, "scenario").await;
    assert_eq!(
        (hello["robots"].as_u64(), hello["mode"].as_str()),
        (Some(20), Some("live"))
    );
    let (h, len) = frame(&mut ws).await;
    assert_eq!((h.tick, h.robots, len), (0, 20, header_len(2) + 6 * 20));

    send(&mut ws, "not json").await;
    assert!(error(&mut ws).await.starts_with("malformed command"));
    send(&mut ws, r#"{"type":"place","robot":"zero","x":0,"y":0}"#).await;
    assert!(error(&mut ws).await.starts_with("malformed command"));
    send(&mut ws, r#"{"type":"place","robot":20,"x":0,"y":0}"#).await;
    assert!(error(&mut ws).await.contains("N = 20"));
    send(
        &mut ws,
        r#"{"type":"configure","arena":1,"robots":20001,"informed":0,"profile":"paper"}"#,
    )
    .await;
    let e = error(&mut ws).await;
    assert!(e.contains("20000"), "{e}");
    send(&mut ws, r#"{"type":"speed","ticks_per_second":4000000}"#).await;
    assert!(error(&mut ws).await.contains("1000000"));
    ws.send(Message::Binary(vec![1, 2, 3].into()))
        .await
        .unwrap();
    assert!(error(&mut ws).await.contains("binary"));
    // Over the soft limit: an error reply, the connection stays usable.
    let big = format!(r#"{{"type":"play","pad":"{}"}}"#, "x".repeat(8000));
    send(&mut ws, &big).await;
    assert!(error(&mut ws).await.contains("at most 4096 bytes"));

    send(&mut ws, r#"{"type":"step","ticks":3}"#).await;
    loop {
        let (h, _) = frame(&mut ws).await;
        if h.tick == 3 {
            break;
        }
    }
    send(
        &mut ws,
        r#"{"type":"configure","arena":2,"robots":30,"informed":0.5,"profile":"paper"}"#,
    )
    .await;
    let hello = text_of(&mut ws, "scenario").await;
    assert_eq!(
        (hello["robots"].as_u64(), hello["informed_count"].as_u64()),
        (Some(30), Some(15))
    );
    let (h, len) = frame(&mut ws).await;
    assert_eq!((h.tick, len), (0, header_len(2) + 6 * 30));
}

#[tokio::test]
async fn a_huge_message_closes_only_its_own_connection() {
    let server = live(20).await;
    let mut ws = connect(server.addr).await;
    let _ = text_of(&mut ws, "scenario").await;
    let huge = "x".repeat(200 * 1024);
    let _ = ws.send(Message::Text(huge.into())).await;
    // The server refuses it: a close frame (1009) or a dropped connection.
    let closed = tokio::time::timeout(Duration::from_secs(10), async {
        loop {
            match ws.next().await {
                None | Some(Err(_)) => return None,
                Some(Ok(Message::Close(f))) => return f.map(|f| u16::from(f.code)),
                Some(Ok(_)) => {}
            }
        }
    })
    .await
    .expect("closed within 10 s");
    assert!(closed.is_none() || closed == Some(1009), "{closed:?}");
    // The server still serves others.
    let mut other = connect(server.addr).await;
    assert_eq!(text_of(&mut other, "scenario").await["robots"], 20);
}

#[tokio::test]
async fn tabs_run_their_own_simulations_and_free_them_on_close() {
    let server = live(20).await;
    let mut a = connect(server.addr).await;
    let mut b = connect(server.addr).await;
    let _ = text_of(&mut a, "scenario").await;
    let _ = text_of(&mut b, "scenario").await;
    assert_eq!(server.sessions.load(Ordering::SeqCst), 2);
    send(&mut a, r#"{"type":"step","ticks":7}"#).await;
    loop {
        if frame(&mut a).await.0.tick == 7 {
            break;
        }
    }
    send(&mut b, r#"{"type":"step","ticks":2}"#).await;
    loop {
        let t = frame(&mut b).await.0.tick;
        assert!(t <= 2, "tab b sees tab a's run: tick {t}");
        if t == 2 {
            break;
        }
    }
    a.close(None).await.unwrap();
    drop(a);
    drop(b);
    let freed = tokio::time::timeout(Duration::from_secs(10), async {
        while server.sessions.load(Ordering::SeqCst) != 0 {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await;
    assert!(
        freed.is_ok(),
        "sessions left: {}",
        server.sessions.load(Ordering::SeqCst)
    );
}

#[tokio::test]
async fn cross_origin_pages_are_refused() {
    let server = live(20).await;
    let mut req = format!("ws://{}/ws", server.addr)
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Origin", "http://evil.example".parse().unwrap());
    assert!(tokio_tungstenite::connect_async(req).await.is_err());
    let mut req = format!("ws://{}/ws", server.addr)
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Origin", format!("http://{}", server.addr).parse().unwrap());
    assert!(tokio_tungstenite::connect_async(req).await.is_ok());
}

#[tokio::test]
async fn replay_plays_a_recording_read_only() {
    let mut sc = scenario(20);
    sc.ticks = 200;
    let mut rec = Recorder::create(Vec::new(), &sc, 5, 10).unwrap();
    roost_core::run_observed(
        &sc,
        5,
        roost_core::Stepping::Serial,
        |w: &roost_core::Swarm| rec.observe(w).unwrap(),
    )
    .unwrap();
    let replay = Replay::from_bytes(&rec.finish().unwrap()).unwrap();
    let server = start(Source::Replay(Arc::new(replay))).await;
    let mut ws = connect(server.addr).await;
    let hello = text_of(&mut ws, "scenario").await;
    assert_eq!(
        (hello["mode"].as_str(), hello["frames"].as_u64()),
        (Some("replay"), Some(21))
    );
    let series = text_of(&mut ws, "series").await;
    assert_eq!(series["ticks"].as_array().unwrap().len(), 21);
    send(&mut ws, r#"{"type":"seek","frame":12}"#).await;
    loop {
        let (h, _) = frame(&mut ws).await;
        if h.frame == 12 {
            assert!(h.replay);
            assert_eq!((h.tick, h.frames), (120, 21));
            break;
        }
    }
    send(&mut ws, r#"{"type":"seek","frame":21}"#).await;
    assert!(error(&mut ws).await.contains("21 frames"));
    send(&mut ws, r#"{"type":"place","robot":0,"x":0,"y":0}"#).await;
    assert!(error(&mut ws).await.contains("read-only"));
}

/// A WebSocket handshake by hand, so that the frames sent after it can
/// break the rules the tungstenite client enforces.
async fn raw_ws(addr: std::net::SocketAddr) -> tokio::net::TcpStream {
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    let req = format!(
        "GET /ws HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
    );
    s.write_all(req.as_bytes()).await.unwrap();
    let mut head = Vec::new();
    while !head.ends_with(b"\r\n\r\n") {
        head.push(s.read_u8().await.unwrap());
    }
    assert!(
        head.starts_with(b"HTTP/1.1 101"),
        "{}",
        String::from_utf8_lossy(&head)
    );
    s
}

/// Reads server frames up to the close frame: its code and reason (`None`
/// when the connection ends without one).
async fn close_reason(s: &mut tokio::net::TcpStream) -> Option<(u16, String)> {
    tokio::time::timeout(Duration::from_secs(10), async {
        loop {
            let mut h = [0u8; 2];
            s.read_exact(&mut h).await.ok()?;
            let len = match h[1] & 0x7f {
                126 => u64::from(s.read_u16().await.ok()?),
                127 => s.read_u64().await.ok()?,
                n => u64::from(n),
            };
            let mut payload = vec![0; len as usize];
            s.read_exact(&mut payload).await.ok()?;
            if h[0] & 0x0f == 8 {
                let code = u16::from_be_bytes([payload[0], payload[1]]);
                return Some((code, String::from_utf8(payload[2..].to_vec()).unwrap()));
            }
        }
    })
    .await
    .expect("closed within 10 s")
}

/// A client frame: FIN, `opcode`, masked with a zero key (payload as is).
fn masked(opcode: u8, payload: &[u8]) -> Vec<u8> {
    assert!(payload.len() < 126);
    let mut f = vec![0x80 | opcode, 0x80 | payload.len() as u8, 0, 0, 0, 0];
    f.extend_from_slice(payload);
    f
}

#[tokio::test]
async fn bad_frames_close_with_their_own_reason() {
    let server = live(20).await;
    // Invalid UTF-8 in a text frame: 1007 and what the server expects.
    let mut s = raw_ws(server.addr).await;
    s.write_all(&masked(1, &[b'{', 0xff, 0xfe, b'}']))
        .await
        .unwrap();
    let (code, reason) = close_reason(&mut s).await.expect("a close frame");
    assert_eq!(
        (code, reason.as_str()),
        (1007, "messages must be UTF-8 JSON")
    );
    // An unmasked client frame: a protocol error, said as such.
    let mut s = raw_ws(server.addr).await;
    s.write_all(&[0x81, 0x02, b'h', b'i']).await.unwrap();
    let (code, reason) = close_reason(&mut s).await.expect("a close frame");
    assert_eq!(code, 1002, "{reason}");
    assert!(reason.starts_with("protocol error: "), "{reason}");
    assert!(!reason.contains("4096"), "{reason}");
    // A reserved opcode: also a protocol error.
    let mut s = raw_ws(server.addr).await;
    s.write_all(&masked(3, b"x")).await.unwrap();
    let (code, reason) = close_reason(&mut s).await.expect("a close frame");
    assert_eq!(code, 1002, "{reason}");
    assert!(reason.starts_with("protocol error: "), "{reason}");
    // Over the hard limit: 1009 and the size (a valid frame header that
    // announces 100 kB, refused before its payload is read).
    let mut s = raw_ws(server.addr).await;
    let mut big = vec![0x81, 0x80 | 127];
    big.extend_from_slice(&(100_000u64).to_be_bytes());
    big.extend_from_slice(&[0, 0, 0, 0]);
    s.write_all(&big).await.unwrap();
    let (code, reason) = close_reason(&mut s).await.expect("a close frame");
    assert_eq!(code, 1009, "{reason}");
    assert!(reason.contains("at most 4096 bytes"), "{reason}");
    // The server still serves others.
    let mut other = connect(server.addr).await;
    assert_eq!(text_of(&mut other, "scenario").await["robots"], 20);
}

#[tokio::test]
async fn absurd_places_are_refused_over_the_socket() {
    let server = live(20).await;
    let mut ws = connect(server.addr).await;
    let _ = text_of(&mut ws, "scenario").await;
    send(&mut ws, r#"{"type":"place","robot":0,"x":1e300,"y":0}"#).await;
    let e = error(&mut ws).await;
    assert!(e.starts_with("place") && e.contains("1e300"), "{e}");
    send(&mut ws, r#"{"type":"place","robot":0,"x":1e400,"y":0}"#).await;
    assert!(error(&mut ws).await.starts_with("malformed command"));
}

/// GET `path` naming `host` in the Host header.
async fn get_as(addr: std::net::SocketAddr, host: &str, path: &str) -> (u16, String) {
    http_raw(addr, &format!("GET {path} HTTP/1.1\r\nHost: {host}\r\n")).await
}

/// The status of a WebSocket handshake with these Host and Origin headers.
async fn upgrade_as(addr: std::net::SocketAddr, host: &str, origin: Option<&str>) -> u16 {
    let origin = origin.map_or(String::new(), |o| format!("Origin: {o}\r\n"));
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    let req = format!(
        "GET /ws HTTP/1.1\r\nHost: {host}\r\n{origin}Upgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
    );
    s.write_all(req.as_bytes()).await.unwrap();
    let mut line = Vec::new();
    while !line.ends_with(b"\r\n") {
        line.push(s.read_u8().await.unwrap());
    }
    String::from_utf8(line)
        .unwrap()
        .split(' ')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap()
}

/// The value of response header `name` (lower case), if present.
fn header_of<'a>(response: &'a str, name: &str) -> Option<&'a str> {
    let head = response.split("\r\n\r\n").next().unwrap();
    head.split("\r\n").skip(1).find_map(|l| {
        let (k, v) = l.split_once(':')?;
        k.eq_ignore_ascii_case(name).then(|| v.trim())
    })
}

#[tokio::test]
async fn foreign_host_names_are_refused() {
    // DNS rebinding: attacker.example re-resolved to 127.0.0.1 makes the
    // attacker's page same-origin with the viewer; its requests still
    // name attacker.example.
    let server = live(20).await;
    let (addr, port) = (server.addr, server.addr.port());
    let attacker = format!("attacker.example:{port}");
    let (status, body) = get_as(addr, &attacker, "/").await;
    assert_eq!(status, 403, "{body}");
    assert!(body.contains("Host") && !body.contains("<canvas"), "{body}");
    assert_eq!(get_as(addr, &attacker, "/app.js").await.0, 403);
    assert_eq!(
        upgrade_as(addr, &attacker, Some(&format!("http://{attacker}"))).await,
        403
    );
    // No port, another port, no Host at all, two Hosts.
    for host in [
        "127.0.0.1".to_string(),
        "localhost".to_string(),
        format!("127.0.0.1:{}", port.wrapping_add(1)),
    ] {
        assert_eq!(get_as(addr, &host, "/").await.0, 403, "{host}");
    }
    assert_eq!(http_raw(addr, "GET / HTTP/1.1\r\n").await.0, 403);
    let two = format!("GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nHost: {attacker}\r\n");
    assert_eq!(http_raw(addr, &two).await.0, 403);
    // The loopback names with the served port are answered.
    for name in ["localhost", "127.0.0.1", "[::1]"] {
        let host = format!("{name}:{port}");
        assert_eq!(get_as(addr, &host, "/").await.0, 200, "{host}");
    }
    // A WebSocket's Origin must be an accepted host, not merely the
    // request's own Host.
    let local = format!("127.0.0.1:{port}");
    assert_eq!(
        upgrade_as(addr, &local, Some(&format!("http://localhost:{port}"))).await,
        101
    );
    assert_eq!(
        upgrade_as(addr, &local, Some(&format!("http://{attacker}"))).await,
        403
    );
    assert_eq!(upgrade_as(addr, &local, Some("null")).await, 403);
    assert_eq!(upgrade_as(addr, &local, None).await, 101);
}

#[tokio::test]
async fn allowed_host_names_extend_the_list() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let options = Options {
        allow_hosts: vec![
            "viewer.lan".parse().unwrap(),
            "proxy.example:8443".parse().unwrap(),
        ],
        ..Options::default()
    };
    let source = Source::Live {
        scenario: Box::new(scenario(20)),
        seed: 1,
    };
    let server = serve_with(listener, source, options).await.unwrap();
    let (addr, port) = (server.addr, server.addr.port());
    assert_eq!(
        get_as(addr, &format!("viewer.lan:{port}"), "/").await.0,
        200
    );
    assert_eq!(get_as(addr, "proxy.example:8443", "/").await.0, 200);
    assert_eq!(
        get_as(addr, &format!("proxy.example:{port}"), "/").await.0,
        403
    );
    assert_eq!(
        upgrade_as(
            addr,
            "proxy.example:8443",
            Some("https://proxy.example:8443")
        )
        .await,
        101
    );
    assert!(server
        .accepted_hosts
        .contains(&"proxy.example:8443".to_string()));
}

#[tokio::test]
async fn every_response_carries_the_security_headers() {
    let server = live(20).await;
    let addr = server.addr;
    let host = addr.to_string();
    for path in ["/", "/index.html", "/app.js", "/style.css", "/missing"] {
        let (_, response) = get_as(addr, &host, path).await;
        let csp = header_of(&response, "content-security-policy").expect(path);
        assert!(csp.starts_with("default-src 'self';"), "{path}: {csp}");
        assert!(csp.contains("script-src 'self';"), "{path}: {csp}");
        assert!(
            csp.contains(&format!("connect-src 'self' ws://{host} wss://{host};")),
            "{path}: {csp}"
        );
        assert!(!csp.contains("unsafe-inline"), "{path}: {csp}");
        assert_eq!(
            header_of(&response, "x-content-type-options"),
            Some("nosniff")
        );
        assert_eq!(header_of(&response, "referrer-policy"), Some("no-referrer"));
    }
    // Refusals too (with a policy that allows nothing).
    let (status, response) = get_as(addr, "attacker.example", "/").await;
    assert_eq!(status, 403);
    assert_eq!(
        header_of(&response, "content-security-policy"),
        Some("default-src 'none'; frame-ancestors 'none'")
    );
    assert_eq!(
        header_of(&response, "x-content-type-options"),
        Some("nosniff")
    );
    assert_eq!(header_of(&response, "referrer-policy"), Some("no-referrer"));
}

#[tokio::test]
async fn slow_requests_are_cut_off_and_cannot_lock_others_out() {
    assert_eq!(
        Options::default().header_read_timeout,
        Duration::from_secs(10)
    );
    let timeout = Duration::from_secs(1);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let options = Options {
        header_read_timeout: timeout,
        max_http_connections: 16,
        ..Options::default()
    };
    let source = Source::Live {
        scenario: Box::new(scenario(20)),
        seed: 1,
    };
    let server = serve_with(listener, source, options).await.unwrap();
    let addr = server.addr;
    let start = std::time::Instant::now();
    // Three times the limit: half a request line each, then nothing; and
    // one that sends nothing at all.
    let mut slow = Vec::new();
    for _ in 0..48 {
        let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
        s.write_all(b"GET / HT").await.unwrap();
        slow.push(s);
    }
    slow.push(tokio::net::TcpStream::connect(addr).await.unwrap());
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert!(
        server.http_connections() <= 16,
        "{}",
        server.http_connections()
    );
    // A normal request is still answered, at once.
    let (status, _) = tokio::time::timeout(Duration::from_millis(500), http_status(addr, "/"))
        .await
        .expect("an answer while the slow connections are open");
    assert_eq!(status, 200);
    // So is a WebSocket.
    let mut ws = connect(addr).await;
    assert_eq!(text_of(&mut ws, "scenario").await["robots"], 20);
    // A kept-alive connection that goes idle after its response is closed
    // like the others.
    let mut idle = tokio::net::TcpStream::connect(addr).await.unwrap();
    idle.write_all(format!("GET /style.css HTTP/1.1\r\nHost: {addr}\r\n\r\n").as_bytes())
        .await
        .unwrap();
    let mut first = [0u8; 12];
    idle.read_exact(&mut first).await.unwrap();
    assert_eq!(&first, b"HTTP/1.1 200");
    slow.push(idle);
    // Every slow connection is closed within the timeout (evicted ones
    // sooner), and the slots are freed.
    for (k, mut s) in slow.into_iter().enumerate() {
        let mut sink = Vec::new();
        let closed = tokio::time::timeout(timeout * 3, s.read_to_end(&mut sink)).await;
        assert!(closed.is_ok(), "connection {k} still open");
    }
    assert!(start.elapsed() < timeout * 3, "{:?}", start.elapsed());
    assert_eq!(server.http_connections(), 0);
    // The WebSocket is not an HTTP connection: the timeout leaves it be.
    send(&mut ws, r#"{"type":"step","ticks":2}"#).await;
    loop {
        if frame(&mut ws).await.0.tick == 2 {
            break;
        }
    }
}

/// A server whose WebSocket timers are short enough for a test.
async fn live_with_timers(n: u32, ping: u64, idle: u64) -> Running {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let options = Options {
        ping_interval: Duration::from_millis(ping),
        idle_timeout: Duration::from_millis(idle),
        ..Options::default()
    };
    let source = Source::Live {
        scenario: Box::new(scenario(n)),
        seed: 1,
    };
    serve_with(listener, source, options).await.unwrap()
}

#[tokio::test]
async fn silent_viewers_are_closed_and_free_their_slots() {
    // Every slot taken by clients that finish the handshake and then say
    // nothing (they never read, so never answer a ping).
    let server = live_with_timers(10, 100, 400).await;
    let mut silent = Vec::new();
    for _ in 0..roost_view::server::MAX_SESSIONS_PER_ADDRESS {
        silent.push(raw_ws(server.addr).await);
    }
    // One address may hold no more than its share: the next is refused.
    let mut over = connect(server.addr).await;
    assert!(error(&mut over).await.contains("from this address"));
    // Once the idle timeout has passed, the silent ones are gone and a new
    // viewer is served.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    assert_eq!(server.sessions.load(Ordering::SeqCst), 0);
    let mut fresh = connect(server.addr).await;
    assert_eq!(text_of(&mut fresh, "scenario").await["robots"], 10);
    // A viewer that answers pings stays past the idle timeout.
    for _ in 0..12 {
        tokio::time::sleep(Duration::from_millis(100)).await;
        // Reading answers the server's pings (tungstenite queues the pong).
        let _ = tokio::time::timeout(Duration::from_millis(50), fresh.next()).await;
    }
    send(&mut fresh, r#"{"type":"pause"}"#).await;
    assert_eq!(server.sessions.load(Ordering::SeqCst), 1);
    drop(silent);
}

#[tokio::test]
async fn the_scenario_message_names_every_informed_group() {
    let mut s = scenario(20);
    s.informed = 0.1;
    s.groups = vec![roost_core::Group {
        name: "A".into(),
        proportion: 0.25,
        accepts: vec!["white".into()],
    }];
    let server = start(Source::Live {
        scenario: Box::new(s),
        seed: 1,
    })
    .await;
    let mut ws = connect(server.addr).await;
    let hello = text_of(&mut ws, "scenario").await;
    assert_eq!(hello["informed_count"], 2);
    assert_eq!(hello["informed_total"], 7);
    let groups = hello["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 2);
    assert_eq!(
        (groups[1]["name"].as_str(), groups[1]["count"].as_u64()),
        (Some("A"), Some(5))
    );
}
