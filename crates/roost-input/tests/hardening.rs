//! Plans and scenarios that used to be accepted with silently wrong results
//! or unreadable messages: each is refused naming the field, the value and
//! what was expected.

use roost_input::plan::Plan;

fn refused(text: &str) -> String {
    match Plan::from_toml_str(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const HEAD: &str = "version = 1\nreplicates = 2\n[base]\nticks = 100\n[axes]\n";

#[test]
fn a_count_beyond_its_field_is_refused_never_wrapped() {
    // 4294967346 wrapped to N = 50 through `as u32`.
    let e = refused(&format!("{HEAD}robots = [4294967346, 100]\n"));
    assert!(
        e.contains("axes.robots = 4294967346") && e.contains("1..=50000000"),
        "{e}"
    );
    let e = refused(&format!(
        "{HEAD}robots = {{ from = 9007199254740993, to = 9007199254740995, step = 1 }}\n"
    ));
    assert!(e.contains("axes.robots = 9007199254740993"), "{e}");
    let e = refused(&format!("{HEAD}ticks = [1000000000001]\n"));
    assert!(e.contains("axes.ticks = 1000000000001"), "{e}");
    // The largest counts are accepted.
    Plan::from_toml_str(&format!("{HEAD}ticks = [1000000000000]\n")).unwrap();
}

#[test]
fn a_fractional_range_on_a_count_names_the_part_that_is_not_an_integer() {
    let e = refused(&format!(
        "{HEAD}robots = {{ from = 20, to = 30.5, step = 2 }}\n"
    ));
    assert!(
        e.contains("axes.robots.to = 30.5") && e.contains("an integer"),
        "{e}"
    );
}

#[test]
fn minus_zero_and_zero_are_one_value() {
    let e = refused(&format!("{HEAD}informed = [0.0, -0.0]\n"));
    assert!(e.contains("axes.informed"), "{e}");
    let e = refused(&format!("{HEAD}\"group.A\" = [0.0, -0.0]\n"));
    assert!(e.contains("group.A"), "{e}");
}

#[test]
fn a_range_of_10_to_the_300_values_is_counted_in_scientific_notation() {
    let e = refused(&format!(
        "{HEAD}informed = {{ from = 0.0, to = 1.0, step = 1e-300 }}\n"
    ));
    assert!(e.contains("1.000e300") && e.len() < 300, "{e}");
}

#[test]
fn a_bad_n_cap_says_what_it_takes() {
    let e = refused(&format!("{HEAD}\"controller.n_cap\" = [-1]\n"));
    assert!(
        e.contains("n_cap") && e.contains("\"none\"") && !e.contains("untagged"),
        "{e}"
    );
}
