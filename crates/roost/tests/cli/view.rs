//! `roost view`, `roost render` and `roost run --record`: the command-line
//! contract, run against the built binary.

use crate::roost;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn tmp(name: &str) -> PathBuf {
    crate::scratch("view", name)
}

/// A running `roost view`, killed on drop.
struct Server {
    child: Child,
    url: String,
    stderr: std::process::ChildStderr,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn view(args: &[&str]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_roost"))
        .arg("view")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start roost view");
    let stdout = child.stdout.take().unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let line = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("a first stdout line within 20 s");
    let url = line
        .trim()
        .strip_prefix("roost view: ")
        .unwrap_or_else(|| panic!("first line names the URL: {line:?}"))
        .to_string();
    Server { child, url, stderr }
}

/// Status code of a raw GET (the path is sent exactly as given).
fn get(url: &str, path: &str) -> u16 {
    let host = url.trim_start_matches("http://").trim_end_matches('/');
    get_as(url, host, path)
}

/// Status code of a raw GET to the server at `url` naming `host` in the
/// Host header.
fn get_as(url: &str, host: &str, path: &str) -> u16 {
    let addr = url.trim_start_matches("http://").trim_end_matches('/');
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out.split(' ').nth(1).unwrap().parse().unwrap()
}

#[test]
fn view_prints_its_url_and_serves_the_page_only() {
    let server = view(&["--robots", "30", "--port", "0"]);
    assert!(
        server.url.starts_with("http://127.0.0.1:"),
        "{}",
        server.url
    );
    assert_eq!(get(&server.url, "/"), 200);
    assert_eq!(get(&server.url, "/app.js"), 200);
    assert_eq!(get(&server.url, "/../Cargo.toml"), 404);
    assert_eq!(get(&server.url, "/%2e%2e/etc/passwd"), 404);
}

#[test]
fn view_refuses_swarms_above_the_bound() {
    let o = roost(&["view", "--robots", "30000"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("at most 20000 robots"), "{err}");
}

/// Lines of the server's stderr up to the "(Ctrl-C ...)" one.
fn banner(server: &mut Server) -> Vec<String> {
    let mut lines = Vec::new();
    let mut reader = BufReader::new(&mut server.stderr);
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line).unwrap() == 0 || line.starts_with("(Ctrl-C") {
            return lines;
        }
        lines.push(line.trim_end().to_string());
    }
}

#[test]
fn view_warns_when_bound_beyond_loopback() {
    let mut server = view(&["--bind", "0.0.0.0", "--port", "0"]);
    let lines = banner(&mut server);
    assert!(lines[0].starts_with("warning: --bind 0.0.0.0"), "{lines:?}");
    // Without --allow-host: which Host names are answered, and how to add
    // the one clients use.
    assert!(
        lines[1].starts_with("warning: --bind 0.0.0.0: only requests whose Host is 0.0.0.0")
            && lines[1].contains("--allow-host NAME[:PORT]"),
        "{lines:?}"
    );
    let port = server.url.rsplit(':').next().unwrap().trim_end_matches('/');
    assert_eq!(get_as(&server.url, &format!("localhost:{port}"), "/"), 200);
    assert_eq!(get_as(&server.url, &format!("192.0.2.7:{port}"), "/"), 403);
}

#[test]
fn view_answers_only_to_its_own_host_names() {
    let server = view(&["--port", "0"]);
    let port = server.url.rsplit(':').next().unwrap().trim_end_matches('/');
    // DNS rebinding: the attacker's name resolved to 127.0.0.1.
    assert_eq!(
        get_as(&server.url, &format!("attacker.example:{port}"), "/"),
        403
    );
    assert_eq!(get_as(&server.url, &format!("localhost:{port}"), "/"), 200);
    assert_eq!(get_as(&server.url, "localhost", "/"), 403);
    drop(server);

    let mut server = view(&[
        "--port",
        "0",
        "--allow-host",
        "Viewer.LAN",
        "--allow-host",
        "proxy.example:8443",
    ]);
    let lines = banner(&mut server);
    let port = server.url.rsplit(':').next().unwrap().trim_end_matches('/');
    assert!(
        lines.iter().any(|l| l.starts_with("answering to Host ")
            && l.contains(&format!("viewer.lan:{port}"))
            && l.contains("proxy.example:8443")),
        "{lines:?}"
    );
    assert_eq!(get_as(&server.url, &format!("viewer.lan:{port}"), "/"), 200);
    assert_eq!(get_as(&server.url, "proxy.example:8443", "/"), 200);
    assert_eq!(
        get_as(&server.url, &format!("attacker.example:{port}"), "/"),
        403
    );

    let o = roost(&["view", "--allow-host", "http://viewer.lan/"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--allow-host")
            && err.contains("http://viewer.lan/")
            && err.contains("expected NAME or NAME:PORT"),
        "{err}"
    );
}

#[test]
fn render_writes_a_gif_with_one_frame_per_k_ticks_and_png_frames() {
    let dir = tmp("render");
    let gif = dir.join("run.gif");
    let frames = dir.join("frames");
    let o = roost(&[
        "render",
        "--robots",
        "20",
        "--informed",
        "0.3",
        "--ticks",
        "300",
        "--every",
        "50",
        "--size",
        "64",
        "--out",
        gif.to_str().unwrap(),
        "--frames",
        frames.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(
        roost_view::render::inspect_gif(&bytes).unwrap(),
        (64, 64, 7)
    );
    let mut pngs: Vec<_> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    pngs.sort();
    assert_eq!(pngs.len(), 7);
    assert!(pngs[0].ends_with("frame-000000.png"));
    assert!(std::fs::read(&pngs[6])
        .unwrap()
        .starts_with(b"\x89PNG\r\n\x1a\n"));
    let bad = roost(&["render", "--size", "4", "--out", gif.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("16..=4096"));
}

#[test]
fn run_records_a_trajectory_that_view_replays() {
    let dir = tmp("record");
    let file = dir.join("run.trj");
    let o = roost(&[
        "run",
        "--arena",
        "2",
        "--robots",
        "20",
        "--informed",
        "0.5",
        "--ticks",
        "400",
        "--seed",
        "9",
        "--record",
        file.to_str().unwrap(),
        "--record-every",
        "20",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let replay = roost_view::record::Replay::open(&file).unwrap();
    assert_eq!((replay.len(), replay.seed, replay.every), (21, 9, 20));
    assert_eq!(replay.scenario.robots, 20);
    assert_eq!(replay.scenario.experiment.map(|e| e.number()), Some(2));
    assert_eq!(replay.frame(20).0, 400);
    // The last recorded frame agrees with the run's own result.
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The default kinds are black then white.
    let (_, phi) = &replay.phis()[20];
    let (b, w) = (phi[0], phi[1]);
    assert!(
        (b - v["phi_b"].as_f64().unwrap()).abs() < 1e-9,
        "{b} vs {}",
        v["phi_b"]
    );
    assert!((w - v["phi_w"].as_f64().unwrap()).abs() < 1e-9);

    let server = view(&["--replay", file.to_str().unwrap()]);
    assert_eq!(get(&server.url, "/"), 200);

    std::fs::write(dir.join("junk.trj"), b"hello").unwrap();
    let o = roost(&["view", "--replay", dir.join("junk.trj").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a roost trajectory file"));
}

/// Runs `roost ARGS`, killing it after `secs` seconds: its exit code
/// (`None` when it had to be killed) and stderr.
fn roost_within(args: &[&str], secs: u64) -> (Option<i32>, String) {
    let mut child = crate::roost_cmd(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start roost");
    let deadline = std::time::Instant::now() + Duration::from_secs(secs);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut err = String::new();
    let _ = child.stderr.take().unwrap().read_to_string(&mut err);
    (status.and_then(|s| s.code()), err)
}

#[test]
fn view_refuses_replays_above_the_live_bound() {
    let dir = tmp("replay-bound");
    let file = dir.join("big.trj");
    let o = roost(&[
        "run",
        "--robots",
        "20001",
        "--ticks",
        "1",
        "--record",
        file.to_str().unwrap(),
        "--record-every",
        "1",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Before the bound, the viewer served it (and this test waited on a
    // server): a deadline turns that into a failure.
    let (code, err) = roost_within(&["view", "--replay", file.to_str().unwrap()], 20);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--replay"), "{err}");
    assert!(
        err.contains("20001 robots") && err.contains("at most 20000"),
        "{err}"
    );
}

#[test]
fn zero_frame_periods_are_refused_before_any_file_is_written() {
    let dir = tmp("every-zero");
    let gif = dir.join("run.gif");
    let o = roost(&[
        "render",
        "--robots",
        "20",
        "--ticks",
        "10",
        "--every",
        "0",
        "--out",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--every 0") && err.contains("at least 1"),
        "{err}"
    );
    assert!(!gif.exists(), "a refused render leaves no file behind");

    let trj = dir.join("run.trj");
    let o = roost(&[
        "run",
        "--robots",
        "20",
        "--ticks",
        "10",
        "--record",
        trj.to_str().unwrap(),
        "--record-every",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--record-every 0") && err.contains("at least 1"),
        "{err}"
    );
    assert!(!trj.exists(), "a refused run leaves no file behind");
    let o = roost(&[
        "run",
        "--robots",
        "20",
        "--ticks",
        "10",
        "--record",
        trj.to_str().unwrap(),
        "--record-every",
        "4294967296",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--record-every 4294967296"), "{err}");
    assert!(!trj.exists());
}
