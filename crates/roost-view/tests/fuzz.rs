//! Property tests ("fuzzing") of what the viewer reads from outside: the
//! WebSocket command parser (`protocol::parse`, then `Session::apply`) and
//! the trajectory-file reader (`Replay::from_bytes`, `Replay::open`). Every
//! input must give a value or an error: no panic, no hang (each case is
//! timed), and no allocation beyond a small multiple of the input (a
//! counting allocator measures the peak of each call).
//!
//! By default each property runs a few hundred cases, so that the whole
//! roost-view test run stays within seconds in the ci profile. The long
//! mode runs as many as asked through proptest's own variable, e.g.
//!
//! ```text
//! PROPTEST_CASES=100000 cargo test --profile ci -p roost-view --test fuzz
//! ```
//!
//! A failing case is shrunk and printed; add it to the deterministic tests
//! at the end of this file once fixed.

use std::sync::{Arc, OnceLock};
use std::time::Duration;

use proptest::prelude::*;
use proptest::sample::Index;
use roost_core::{Experiment, Profile, Scenario};
use roost_testkit::{config, measured, Counting};
use roost_view::protocol::{self, Command, Speed, MAX_MESSAGE_BYTES, MAX_SPEED, MAX_STEP};
use roost_view::record::{RecordError, Recorder, Replay};
use roost_view::session::Session;
use roost_view::MAX_ROBOTS;

// The counting allocator (roost-testkit) measures the peak bytes of each call.
#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// What reading `len` bytes of input may hold at once: the input a few
/// times over plus a fixed allowance (parser state, messages).
fn allowance(len: usize) -> usize {
    (1 << 20) + 32 * len
}

/// No case may take this long (they take microseconds to milliseconds).
const CASE_TIME: Duration = Duration::from_secs(5);

// ---------- the command parser ----------

/// Parses `text` and, if it is a command, applies it to a small live
/// session; checks the bounds a parsed command promises.
fn check_command(text: &str) {
    let (parsed, peak, time) = measured(|| protocol::parse(text));
    assert!(
        peak <= allowance(text.len()),
        "{peak} bytes for {} bytes",
        text.len()
    );
    assert!(time < CASE_TIME, "{time:?}");
    let cmd = match parsed {
        Err(e) => {
            // Refusals say why, and do not amplify the input.
            assert!(!e.0.is_empty());
            assert!(e.0.len() <= 512 + text.len(), "{} bytes", e.0.len());
            return;
        }
        Ok(cmd) => cmd,
    };
    assert!(text.len() <= MAX_MESSAGE_BYTES);
    match cmd {
        Command::Step(n) => assert!((1..=MAX_STEP).contains(&n)),
        Command::Speed(Speed::TicksPerSecond(s)) => assert!((1..=MAX_SPEED).contains(&s)),
        Command::Configure(c) => {
            assert!((1..=MAX_ROBOTS).contains(&c.robots));
            assert!(c.informed.is_finite() && (0.0..=1.0).contains(&c.informed));
            if c.robots > 200 {
                return; // valid, but too slow to build a world per case
            }
        }
        Command::Place { x, y, .. } => assert!(x.is_finite() && y.is_finite()),
        _ => {}
    }
    let mut session = small_session();
    let (applied, _, time) = measured(|| {
        let applied = session.apply(cmd);
        let _ = session.frame();
        let _ = session.describe();
        applied
    });
    assert!(time < CASE_TIME, "{cmd:?}: {time:?}");
    if let (Command::Place { robot, x, y }, Ok(_)) = (cmd, &applied) {
        // Placed where asked, or on the wall in the same direction (the
        // clamp once overflowed and sent far points to the centre).
        let r = session.scenario().arena.radius;
        let body = session.scenario().params.robot.body_radius;
        let d = x.hypot(y);
        let (tx, ty) = if d > r {
            (x * r / d, y * r / d)
        } else {
            (x, y)
        };
        let w = session.world().unwrap();
        let (px, py) = (w.xs()[robot as usize], w.ys()[robot as usize]);
        assert!(
            (px - tx).hypot(py - ty) <= 4.0 * body,
            "{cmd:?}: at ({px}, {py})"
        );
    }
    // Whatever was applied, every robot is somewhere on the floor.
    let w = session.world().unwrap();
    let r = session.scenario().arena.radius;
    for (x, y) in w.xs().iter().zip(w.ys()) {
        assert!(
            x.is_finite() && y.is_finite() && x.hypot(*y) <= r + 1e-9,
            "{cmd:?}: ({x}, {y})"
        );
    }
}

fn small_session() -> Session {
    Session::live(
        Scenario::preset(Experiment::I, 20, 0.25, Profile::Paper).unwrap(),
        7,
    )
    .unwrap()
}

const TYPES: &[&str] = &[
    "play",
    "pause",
    "step",
    "speed",
    "reset",
    "configure",
    "select",
    "place",
    "drive",
    "informed",
    "release",
    "seek",
];
const FIELDS: &[&str] = &[
    "type",
    "ticks",
    "ticks_per_second",
    "seed",
    "arena",
    "robots",
    "informed",
    "profile",
    "robot",
    "x",
    "y",
    "motion",
    "value",
    "frame",
];

/// JSON number literals, including ones no f64/u64 holds and invalid ones.
fn number_text() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|v| v.to_string()),
        any::<u64>().prop_map(|v| v.to_string()),
        any::<u32>().prop_map(|v| v.to_string()),
        (0u32..30).prop_map(|v| v.to_string()),
        any::<f64>()
            .prop_filter("finite", |v| v.is_finite())
            .prop_map(|v| format!("{v:e}")),
        (-10.0f64..10.0).prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "0",
            "-0",
            "1",
            "-1",
            "0.5",
            "1.5",
            "1e300",
            "-1e300",
            "1e308",
            "1e309",
            "-1e309",
            "1e-400",
            "1.7976931348623157e308",
            "4294967295",
            "4294967296",
            "18446744073709551615",
            "18446744073709551616",
            "-9223372036854775809",
            "20000",
            "20001",
            "1000",
            "1001",
            "1000000",
            "1000001",
            "00",
            "01",
            "1.",
            ".5",
            "+1",
            "1e",
            "--1",
            "NaN",
            "Infinity",
            "-Infinity",
            "0x10",
        ])
        .prop_map(String::from),
        "[1-9][0-9]{0,400}(\\.[0-9]{1,50})?(e[+-]?[0-9]{1,4})?",
    ]
}

/// JSON strings: the names the protocol knows, NaN-like words, arbitrary
/// text (escaped) and raw escapes (valid or not).
fn string_text() -> impl Strategy<Value = String> {
    let words = prop::sample::select(vec![
        "NaN",
        "nan",
        "Infinity",
        "-Infinity",
        "inf",
        "1e300",
        "0",
        "paper",
        "argos-2018",
        "forward",
        "left",
        "right",
        "still",
        "up",
        "",
    ])
    .prop_map(String::from);
    prop_oneof![
        prop_oneof![
            words,
            ".{0,40}",
            prop::sample::select(TYPES).prop_map(String::from)
        ]
        .prop_map(|s| serde_json::to_string(&s).unwrap()),
        prop::sample::select(vec![
            r#""\ud800""#,
            r#""\udc00\ud800""#,
            r#""\u0000""#,
            r#""\x41""#,
            r#""\"#,
            r#""unterminated"#,
            "\"tab\there\"",
        ])
        .prop_map(String::from),
    ]
}

/// Arbitrary JSON-ish text: leaves, arrays and objects nested a few deep.
fn json_text() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        3 => number_text(),
        2 => string_text(),
        1 => prop::sample::select(vec!["true", "false", "null", "", "[", "{", "}", ","])
            .prop_map(String::from),
    ];
    leaf.prop_recursive(4, 64, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(|v| format!("[{}]", v.join(","))),
            prop::collection::vec((field_name(), inner), 0..6).prop_map(|v| object(&v)),
        ]
    })
}

fn field_name() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(FIELDS).prop_map(String::from),
        1 => ".{0,12}",
    ]
}

fn object(fields: &[(String, String)]) -> String {
    let body: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!("{}:{v}", serde_json::to_string(k).unwrap()))
        .collect();
    format!("{{{}}}", body.join(","))
}

/// Command-shaped objects: a known (sometimes unknown) type and some of
/// the known fields, each with any JSON value, maybe repeated.
fn command_text() -> impl Strategy<Value = String> {
    let ty = prop_oneof![
        6 => prop::sample::select(TYPES).prop_map(|t| serde_json::to_string(t).unwrap()),
        1 => string_text(),
        1 => json_text(),
    ];
    (
        ty,
        prop::collection::vec((field_name(), json_text()), 0..6),
        any::<Index>(),
    )
        .prop_map(|(ty, mut fields, at)| {
            let k = at.index(fields.len() + 1);
            fields.insert(k, ("type".into(), ty));
            object(&fields)
        })
}

/// Well-typed commands with random values: they pass the JSON layer, so
/// the bounds and the session are what is exercised.
fn typed_command() -> impl Strategy<Value = String> {
    let robot = prop_oneof![4 => 0u32..25, 1 => any::<u32>()];
    let coord = prop_oneof![
        3 => -10.0f64..10.0,
        1 => any::<f64>().prop_filter("finite", |v| v.is_finite()),
        1 => prop::sample::select(vec![1e300, -1e300, 1e154, 1e155, f64::MAX, f64::MIN_POSITIVE, -0.0]),
    ];
    let motion = prop::sample::select(vec!["forward", "left", "right", "still", "back"]);
    let profile = prop::sample::select(vec!["paper", "argos-2018", "Paper", ""]);
    prop_oneof![
        Just(r#"{"type":"play"}"#.to_string()),
        Just(r#"{"type":"pause"}"#.to_string()),
        prop_oneof![0u32..1100, any::<u32>()]
            .prop_map(|n| format!(r#"{{"type":"step","ticks":{n}}}"#)),
        any::<u32>().prop_map(|s| format!(r#"{{"type":"speed","ticks_per_second":{s}}}"#)),
        any::<Option<u64>>().prop_map(|s| match s {
            Some(s) => format!(r#"{{"type":"reset","seed":{s}}}"#),
            None => r#"{"type":"reset"}"#.to_string(),
        }),
        (
            0u8..5,
            prop_oneof![4 => 0u32..60, 1 => any::<u32>()],
            -0.5f64..1.5,
            profile
        )
            .prop_map(|(a, n, i, p)| format!(
                r#"{{"type":"configure","arena":{a},"robots":{n},"informed":{i},"profile":"{p}"}}"#
            )),
        prop::option::of(robot.clone()).prop_map(|r| match r {
            Some(r) => format!(r#"{{"type":"select","robot":{r}}}"#),
            None => r#"{"type":"select","robot":null}"#.to_string(),
        }),
        (robot.clone(), coord.clone(), coord)
            .prop_map(|(r, x, y)| format!(r#"{{"type":"place","robot":{r},"x":{x:e},"y":{y:e}}}"#)),
        (robot.clone(), motion)
            .prop_map(|(r, m)| format!(r#"{{"type":"drive","robot":{r},"motion":"{m}"}}"#)),
        (robot.clone(), any::<bool>())
            .prop_map(|(r, v)| format!(r#"{{"type":"informed","robot":{r},"value":{v}}}"#)),
        robot.prop_map(|r| format!(r#"{{"type":"release","robot":{r}}}"#)),
        any::<u32>().prop_map(|f| format!(r#"{{"type":"seek","frame":{f}}}"#)),
    ]
}

proptest! {
    #![proptest_config(config(1000))]

    #[test]
    fn commands_from_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..6000)) {
        check_command(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn commands_from_arbitrary_text(text in ".{0,300}") {
        check_command(&text);
    }

    #[test]
    fn command_shaped_json(text in command_text()) {
        check_command(&text);
    }

    #[test]
    fn well_typed_commands(text in typed_command()) {
        check_command(&text);
    }

    #[test]
    fn json_nested_and_padded(text in json_text(), pad in 0usize..5000) {
        check_command(&text);
        // Around the size limit.
        check_command(&format!(r#"{{"type":"play","pad":{text}}}{}"#, " ".repeat(pad)));
    }
}

// ---------- the trajectory reader ----------

/// Reads `bytes` and, if it is a replay, plays it in a session.
fn check_replay(bytes: &[u8]) {
    let (read, peak, time) = measured(|| Replay::from_bytes(bytes));
    assert!(
        peak <= allowance(bytes.len()),
        "{peak} bytes for {} bytes",
        bytes.len()
    );
    assert!(time < CASE_TIME, "{time:?}");
    let replay = match read {
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return;
        }
        Ok(r) => r,
    };
    assert!(!replay.is_empty());
    assert!((1..=MAX_ROBOTS as usize).contains(&replay.robots()));
    assert!(replay.every >= 1 && replay.scale.is_finite() && replay.scale > 0.0);
    let (_, _, time) = measured(|| {
        for k in 0..replay.len() {
            let (_, cols) = replay.frame(k);
            assert_eq!(cols.len(), 6 * replay.robots());
        }
        assert_eq!(replay.phis().len(), replay.len());
        let mut s = Session::replay(Arc::new(replay.clone()));
        let _ = s.describe();
        let _ = s.series();
        let _ = s.frame();
        for cmd in [
            Command::Step(3),
            Command::Seek(0),
            Command::Seek(u32::MAX),
            Command::Select(Some(0)),
            Command::Play,
            Command::Speed(Speed::Max),
        ] {
            let _ = s.apply(cmd);
            let _ = s.advance(Duration::from_millis(100), Duration::from_millis(5));
            let _ = s.frame();
        }
    });
    assert!(time < CASE_TIME, "{time:?}");
}

/// A valid recording: 5 robots in arena II, frames every 10 ticks.
fn recording() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let mut sc = Scenario::preset(Experiment::II, 5, 0.4, Profile::Paper).unwrap();
        sc.ticks = 40;
        let mut rec = Recorder::create(Vec::new(), &sc, 3, 10).unwrap();
        roost_core::run_observed(
            &sc,
            3,
            roost_core::Stepping::Serial,
            |w: &roost_core::Swarm| rec.observe(w).unwrap(),
        )
        .unwrap();
        rec.finish().unwrap()
    })
}

/// The parts of the valid recording: fixed header, scenario TOML, frames.
fn parts() -> (Vec<u8>, String, Vec<u8>) {
    let b = recording();
    let toml_len = u32::from_le_bytes(b[36..40].try_into().unwrap()) as usize;
    (
        b[..40].to_vec(),
        String::from_utf8(b[40..40 + toml_len].to_vec()).unwrap(),
        b[40 + toml_len..].to_vec(),
    )
}

fn assemble(mut head: Vec<u8>, toml: &str, frames: &[u8]) -> Vec<u8> {
    head[36..40].copy_from_slice(&(toml.len() as u32).to_le_bytes());
    head.extend_from_slice(toml.as_bytes());
    head.extend_from_slice(frames);
    head
}

/// One damage to a whole file.
#[derive(Clone, Debug)]
enum Damage {
    Truncate(Index),
    Flip(Index, u8),
    Overwrite(Index, Vec<u8>),
    Insert(Index, Vec<u8>),
    Remove(Index, Index),
    Append(Vec<u8>),
    /// A header field (offset, width) set to these bytes.
    Field(usize, Vec<u8>),
}

fn damage() -> impl Strategy<Value = Damage> {
    let field = prop_oneof![
        Just((8usize, 2usize)),
        Just((10, 2)),
        Just((12, 4)),
        Just((16, 8)),
        Just((24, 4)),
        Just((28, 8)),
        Just((36, 4)),
    ];
    let value = |width: usize| {
        prop_oneof![
            Just(vec![0u8; width]),
            Just(vec![0xff; width]),
            Just({
                let mut v = vec![0u8; width];
                v[0] = 1;
                v
            }),
            prop::collection::vec(any::<u8>(), width),
        ]
    };
    prop_oneof![
        any::<Index>().prop_map(Damage::Truncate),
        (any::<Index>(), 1u8..=255).prop_map(|(i, x)| Damage::Flip(i, x)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, v)| Damage::Overwrite(i, v)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..64))
            .prop_map(|(i, v)| Damage::Insert(i, v)),
        (any::<Index>(), any::<Index>()).prop_map(|(i, n)| Damage::Remove(i, n)),
        prop::collection::vec(any::<u8>(), 1..200).prop_map(Damage::Append),
        field
            .prop_flat_map(move |(at, width)| value(width).prop_map(move |v| Damage::Field(at, v))),
    ]
}

fn apply(bytes: &mut Vec<u8>, d: &Damage) {
    if bytes.is_empty() {
        return;
    }
    match d {
        Damage::Truncate(i) => bytes.truncate(i.index(bytes.len())),
        Damage::Flip(i, x) => {
            let k = i.index(bytes.len());
            bytes[k] ^= x;
        }
        Damage::Overwrite(i, v) => {
            let k = i.index(bytes.len());
            for (j, b) in v.iter().enumerate() {
                if let Some(slot) = bytes.get_mut(k + j) {
                    *slot = *b;
                }
            }
        }
        Damage::Insert(i, v) => {
            let k = i.index(bytes.len() + 1);
            bytes.splice(k..k, v.iter().copied());
        }
        Damage::Remove(i, n) => {
            let k = i.index(bytes.len());
            let end = k + n.index(bytes.len() - k + 1).min(64);
            bytes.drain(k..end.min(bytes.len()));
        }
        Damage::Append(v) => bytes.extend_from_slice(v),
        Damage::Field(at, v) => {
            if bytes.len() >= at + v.len() {
                bytes[*at..at + v.len()].copy_from_slice(v);
            }
        }
    }
}

/// Scenario text edits that keep the file's layout consistent: one line's
/// value replaced (numbers, huge numbers, strings, nesting), or a line
/// dropped or repeated.
fn toml_edit() -> impl Strategy<Value = (Index, u8, String)> {
    let value = prop_oneof![
        number_text(),
        prop::sample::select(vec![
            "1000000000000",
            "4294967296",
            "-1",
            "nan",
            "inf",
            "-inf",
            "1e308",
            "0.0",
            "\"paper\"",
            "\"\"",
            "[]",
            "[1, 2, 3]",
            "{}",
            "true",
            "[[[[[[[[1]]]]]]]]",
        ])
        .prop_map(String::from),
    ];
    (any::<Index>(), 0u8..4, value)
}

fn edit_toml(toml: &str, (line, how, value): &(Index, u8, String)) -> String {
    let mut lines: Vec<String> = toml.lines().map(String::from).collect();
    let k = line.index(lines.len());
    match how {
        0 | 1 => {
            if let Some((key, _)) = lines[k].split_once(" = ") {
                lines[k] = format!("{key} = {value}");
            }
        }
        2 => {
            lines.remove(k);
        }
        _ => {
            let l = lines[k].clone();
            lines.insert(k, l);
        }
    }
    lines.join("\n") + "\n"
}

proptest! {
    #![proptest_config(config(500))]

    #[test]
    fn trajectories_from_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..4096)) {
        check_replay(&bytes);
    }

    #[test]
    fn arbitrary_bytes_after_a_valid_magic(
        version in prop_oneof![Just(1u16), any::<u16>()],
        rest in prop::collection::vec(any::<u8>(), 0..4096),
    ) {
        let mut bytes = b"ROOSTTRJ".to_vec();
        bytes.extend_from_slice(&version.to_le_bytes());
        bytes.extend_from_slice(&rest);
        check_replay(&bytes);
    }

    #[test]
    fn damaged_recordings(damages in prop::collection::vec(damage(), 1..5)) {
        let mut bytes = recording().to_vec();
        for d in &damages {
            apply(&mut bytes, d);
        }
        check_replay(&bytes);
    }

    #[test]
    fn recordings_with_garbage_frames(
        flips in prop::collection::vec((any::<Index>(), any::<u8>()), 1..64),
        every in prop_oneof![Just(10u32), 1u32..3, Just(u32::MAX)],
        scale in prop_oneof![
            Just(1e-5f64),
            Just(f64::MIN_POSITIVE),
            Just(1e300),
            Just(f64::MAX),
            any::<f64>(),
        ],
    ) {
        // The structure stays valid, so the replay opens: positions, states
        // and flags are garbage, and the session must still play them.
        let (mut head, toml, mut frames) = parts();
        head[24..28].copy_from_slice(&every.to_le_bytes());
        head[28..36].copy_from_slice(&scale.to_le_bytes());
        for (i, x) in &flips {
            let k = i.index(frames.len());
            frames[k] ^= x;
        }
        check_replay(&assemble(head, &toml, &frames));
    }

    #[test]
    fn recordings_with_edited_scenarios(
        edits in prop::collection::vec(toml_edit(), 1..4),
        frames_cut in any::<Index>(),
        damages in prop::collection::vec(damage(), 0..2),
    ) {
        let (head, mut toml, mut frames) = parts();
        for e in &edits {
            toml = edit_toml(&toml, e);
        }
        if frames_cut.index(4) == 0 {
            let n = frames_cut.index(frames.len() + 1);
            frames.truncate(n);
        }
        let mut bytes = assemble(head, &toml, &frames);
        for d in &damages {
            apply(&mut bytes, d);
        }
        check_replay(&bytes);
    }
}

// ---------- deterministic cases ----------

#[test]
fn the_valid_recording_reads_back() {
    let r = Replay::from_bytes(recording()).unwrap();
    assert_eq!((r.robots(), r.len()), (5, 5));
    check_replay(recording());
}

#[test]
fn headers_claiming_huge_sizes_are_refused_before_allocating() {
    let (head, toml, frames) = parts();
    // N in the header: u32::MAX, and one above the viewer's bound.
    for n in [u32::MAX, MAX_ROBOTS + 1] {
        let mut h = head.clone();
        h[12..16].copy_from_slice(&n.to_le_bytes());
        let bytes = assemble(h, &toml, &frames);
        let (r, peak, _) = measured(|| Replay::from_bytes(&bytes));
        assert!(matches!(r, Err(RecordError::TooManyRobots(m)) if m == n));
        assert!(peak < 4096, "{peak} bytes allocated to refuse N = {n}");
    }
    // 10^12 robots in the scenario (more than N can say): refused.
    let big = toml.replace("robots = 5", "robots = 1000000000000");
    assert_ne!(big, toml);
    let bytes = assemble(head.clone(), &big, &frames);
    let (r, peak, _) = measured(|| Replay::from_bytes(&bytes));
    assert!(r.is_err());
    assert!(peak <= allowance(bytes.len()), "{peak}");
    // A scenario length of 4 GiB in a file of a few kB.
    let mut h = head.clone();
    h[36..40].copy_from_slice(&u32::MAX.to_le_bytes());
    let mut bytes = h;
    bytes.extend_from_slice(toml.as_bytes());
    bytes.extend_from_slice(&frames);
    let (r, peak, _) = measured(|| Replay::from_bytes(&bytes));
    assert!(r.is_err());
    assert!(peak < 4096, "{peak}");
}

#[test]
fn deep_nesting_is_refused_not_recursed_into() {
    // JSON: serde_json's recursion limit, inside the message bound.
    let deep = format!(r#"{{"type":"select","robot":{}}}"#, "[".repeat(4000));
    assert!(protocol::parse(&deep).is_err());
    // TOML: nested arrays and long dotted keys within the 1 MiB bound,
    // on a thread with the default test stack.
    let (head, _, frames) = parts();
    let handle = std::thread::spawn(move || {
        for toml in [
            format!("version = 1\nx = {}\n", "[".repeat(500_000)),
            format!("version = 1\n{} = 1\n", vec!["a"; 300_000].join(".")),
            format!(
                "version = 1\nx = {}1{}\n",
                "{a = ".repeat(100_000),
                "}".repeat(100_000)
            ),
        ] {
            assert!(toml.len() <= roost_view::record::MAX_SCENARIO_BYTES);
            let bytes = assemble(head.clone(), &toml, &frames);
            assert!(Replay::from_bytes(&bytes).is_err());
        }
    });
    handle.join().expect("no stack overflow or panic");
}

#[test]
fn open_reads_the_header_before_the_rest() {
    // /dev/zero never ends: refused on its first bytes.
    let zero = std::path::Path::new("/dev/zero");
    if zero.exists() {
        assert!(matches!(Replay::open(zero), Err(RecordError::Magic)));
    }
    let dir = std::env::temp_dir().join(format!("roost-view-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("big.trj");
    let mut bytes = recording().to_vec();
    bytes[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    std::fs::write(&file, &bytes).unwrap();
    assert!(matches!(
        Replay::open(&file),
        Err(RecordError::TooManyRobots(u32::MAX))
    ));
    std::fs::write(&file, recording()).unwrap();
    assert_eq!(Replay::open(&file).unwrap().len(), 5);
    let _ = std::fs::remove_dir_all(&dir);
}
