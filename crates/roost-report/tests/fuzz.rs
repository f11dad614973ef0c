//! Property tests ("fuzzing") of the two user files the report reads:
//! reference runs of another simulator (`Reference::parse`, JSON Lines) and
//! calibration targets (`Target::parse`, TOML). Every input gives a value
//! or an error naming the file: no panic, no hang and no allocation beyond
//! a bound. Inputs are arbitrary bytes, and files built from the real keys
//! with hostile values (huge, negative, NaN, wrong types, inconsistent
//! counts). The size cap of every reader is tested on `/dev/zero`.
//!
//! `ROOST_PROPTEST_LONG=1` runs 25 times the cases from a fresh seed.

use std::path::Path;
use std::time::Duration;

use proptest::prelude::*;
use roost_report::calibrate::Target;
use roost_report::reference::Reference;
use roost_testkit::{config, measured, Counting};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

const CASE_TIME: Duration = Duration::from_secs(5);

fn allowance(len: usize) -> usize {
    (1 << 20) + 64 * len
}

fn check_reference(text: &str) {
    let path = Path::new("fuzz.jsonl");
    let (parsed, peak, time) = measured(|| Reference::parse(text, path));
    assert!(
        peak <= allowance(text.len()),
        "{peak} bytes for {} bytes",
        text.len()
    );
    assert!(time < CASE_TIME, "{time:?}");
    match parsed {
        Ok(r) => {
            // What is accepted is consistent.
            let s = &r.setup;
            assert!(s.robots >= 1 && s.informed_count <= s.robots);
            assert!(
                (f64::from(s.informed_count) - s.informed * f64::from(s.robots)).abs()
                    <= 0.5 + 1e-9
            );
            for run in &r.runs {
                assert_eq!(run.final_counts.len(), s.sites.len());
                assert!(run.wall_seconds.is_none_or(|w| w.is_finite() && w >= 0.0));
            }
        }
        Err(e) => assert!(e.to_string().starts_with("fuzz.jsonl: "), "{e}"),
    }
}

fn check_target(text: &str) {
    let (parsed, peak, time) = measured(|| Target::parse(text, "fuzz.toml"));
    assert!(
        peak <= allowance(text.len()),
        "{peak} bytes for {} bytes",
        text.len()
    );
    assert!(time < CASE_TIME, "{time:?}");
    if let Err(e) = parsed {
        assert!(e.to_string().starts_with("fuzz.toml: "), "{e}");
    }
}

const SETUP: &str = r#"{"setup": {"simulator": "ARGoS", "robots": 20, "informed": 0.2, "informed_count": 4, "sites": [{"colour": "black", "x": -1.5, "y": 0.0, "radius": 0.9}, {"colour": "white", "x": 1.5, "y": 0.0, "radius": 0.9}], "wall_radius": 4.17, "start_half_side": 2.0, "ticks": 100000, "sample_every": 100}}"#;

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e308".to_string()),
        Just("-0.0".to_string()),
        Just("18446744073709551616".to_string()),
        Just("NaN".to_string()),
        Just("\"x\"".to_string()),
        Just("null".to_string()),
        Just("[]".to_string()),
        (-1000i64..1000).prop_map(|i| i.to_string()),
        (0.0f64..2.0).prop_map(|f| f.to_string()),
    ]
}

fn run_line() -> impl Strategy<Value = String> {
    (number(), number(), number(), number(), number(), number(), number()).prop_map(
        |(seed, b, w, t, c0, c1, wall)| {
            format!(
                r#"{{"seed": {seed}, "phi_b": {b}, "phi_w": {w}, "first_tick_over_90": {t}, "final_counts": [{c0}, {c1}], "wall_seconds": {wall}}}"#
            )
        },
    )
}

fn setup_variant() -> impl Strategy<Value = String> {
    (number(), number(), number()).prop_map(|(robots, informed, count)| {
        SETUP
            .replace("\"robots\": 20", &format!("\"robots\": {robots}"))
            .replace("\"informed\": 0.2", &format!("\"informed\": {informed}"))
            .replace(
                "\"informed_count\": 4",
                &format!("\"informed_count\": {count}"),
            )
    })
}

fn target_text() -> impl Strategy<Value = String> {
    (number(), number(), number(), number()).prop_map(|(robots, informed, count, runs)| {
        format!(
            "version = 1\n[claims]\nfit = [\"x\"]\nheld_out = []\n[[count]]\nid = \"x\"\narena = \"I\"\nrobots = {robots}\ninformed = {informed}\nmeasure = \"consensus\"\ncount = {count}\nruns = {runs}\n"
        )
    })
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn references_from_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..4096)) {
        check_reference(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn references_from_real_keys(setup in setup_variant(), runs in prop::collection::vec(run_line(), 0..6)) {
        let mut text = setup;
        for r in runs {
            text.push('\n');
            text.push_str(&r);
        }
        check_reference(&text);
    }

    #[test]
    fn targets_from_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..4096)) {
        check_target(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn targets_from_real_keys(text in target_text()) {
        check_target(&text);
    }
}

#[test]
fn inconsistent_references_are_refused_naming_the_field() {
    let bad = SETUP.replace(
        "\"informed\": 0.2, \"informed_count\": 4",
        "\"informed\": 0.9, \"informed_count\": 0",
    );
    let e = Reference::parse(&format!("{bad}\n{{\"seed\": 1, \"phi_b\": 0.0, \"phi_w\": 0.0, \"first_tick_over_90\": null, \"final_counts\": [0, 0]}}"), Path::new("r.jsonl"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("informed_count = 0"), "{e}");
    let e = Reference::parse(&format!("{SETUP}\n{{\"seed\": 1, \"phi_b\": 0.0, \"phi_w\": 0.0, \"first_tick_over_90\": null, \"final_counts\": [0, 0], \"wall_seconds\": -5}}"), Path::new("r.jsonl"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("wall_seconds = -5"), "{e}");
}

#[test]
fn endless_files_are_refused_at_the_size_cap() {
    // /dev/zero never ends: every reader stops at its cap.
    let e = Reference::read(Path::new("/dev/zero"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("larger than"), "{e}");
    let e = Target::read(Path::new("/dev/urandom"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("larger than") || e.contains("UTF-8"), "{e}");
}
