//! Golden values of run identity: the keys and seeds of preset runs and the
//! hashes of the presets. A change here changes every seed or refuses every
//! existing store, so it must be a deliberate model change (CHANGELOG.md).

use roost_core::Profile;
use roost_input::plan::Plan;
use roost_input::seed::run_seed;

#[test]
fn preset_run_keys_and_seeds_are_pinned() {
    // Seeds computed by a separate transcription (Python) of FNV-1a 64 and
    // SplitMix64 over these keys, not by this crate.
    for (key, seed) in [
        (
            "arena=I;robots=20;informed=0.0;rep=0",
            3_493_692_322_031_366_747u64,
        ),
        (
            "arena=I;robots=20;informed=0.1;rep=7",
            12_990_514_458_969_195_964,
        ),
        (
            "arena=III;robots=100;informed=1.0;rep=199",
            9_404_762_265_109_786_474,
        ),
        (
            "arena=II;profile=argos-2018;robots=50;informed=0.3;rep=3",
            16_696_731_303_231_538_191,
        ),
    ] {
        assert_eq!(run_seed(1, key), seed, "{key}");
    }
    let plan = Plan::preset("paper", Profile::Paper).unwrap();
    let runs = plan.runs();
    assert_eq!(runs.len(), 19_800);
    let find = |key: &str| runs.iter().find(|r| r.key == key).map(|r| r.seed);
    assert_eq!(
        find("arena=I;robots=20;informed=0.1;rep=7"),
        Some(12_990_514_458_969_195_964)
    );
    assert_eq!(
        find("arena=III;robots=100;informed=1.0;rep=199"),
        Some(9_404_762_265_109_786_474)
    );
    // The quick preset's runs are the first 20 replicates of the paper's.
    let quick = Plan::preset("quick", Profile::Paper).unwrap();
    for r in quick.runs() {
        assert_eq!(find(&r.key), Some(r.seed), "{}", r.key);
    }
}

#[test]
fn preset_hashes_are_pinned() {
    for (name, profile, hash) in [
        ("paper", Profile::Paper, GOLDEN_PAPER),
        ("quick", Profile::Paper, GOLDEN_QUICK),
        ("quick", Profile::Argos2018, GOLDEN_QUICK_ARGOS),
    ] {
        let plan = Plan::preset(name, profile).unwrap();
        assert_eq!(plan.hash(), hash, "{name} / {profile}");
    }
}

const GOLDEN_PAPER: &str = "7230fc8bab4956b0";
const GOLDEN_QUICK: &str = "5a53af7e794f0d13";
const GOLDEN_QUICK_ARGOS: &str = "dc66f2616790072a";

/// A scenario a user might write, with comments and their own layout.
const SCENARIO: &str = r#"
version = 1
# a two-site arena of my own
robots = 30
informed = 0.1

[arena]
radius = 4.0
sites = [
  { x = -1.5, y = 0.0, radius = 0.9, colour = "black" },
  { x = 1.5, y = 0.0, radius = 0.9, colour = "white" },
]
"#;

/// The same scenario, other comments, other spacing and key order.
const SCENARIO_RESTYLED: &str = r#"version=1
informed=0.1   # ten per cent
robots=30
[arena]
sites=[{colour="black",x=-1.5,y=0.0,radius=0.9},{x=1.5,y=0.0,radius=0.9,colour="white"}]
radius=4.0
"#;

fn inline_plan(scenario: &str, comment: &str) -> Plan {
    let text = format!(
        "{comment}\nversion = 1\nname = \"inline\"\nreplicates = 3\n\n[base]\nticks = 2000\nscenario_toml = '''{scenario}'''\n\n[axes]\ninformed = [0.0, 0.2]\n"
    );
    Plan::from_toml_str(&text).unwrap()
}

#[test]
fn plan_hashes_digest_values_not_text() {
    // An inline scenario with a comment: the hash is pinned, and neither
    // the plan's comments nor the scenario's layout change it.
    let plan = inline_plan(SCENARIO, "");
    assert_eq!(plan.hash(), GOLDEN_INLINE);
    assert_eq!(
        inline_plan(SCENARIO, "# a comment on the plan").hash(),
        GOLDEN_INLINE
    );
    assert_eq!(inline_plan(SCENARIO_RESTYLED, "").hash(), GOLDEN_INLINE);
    // ... while a changed value does.
    let changed = SCENARIO.replace("radius = 4.0", "radius = 4.5");
    assert_ne!(inline_plan(&changed, "").hash(), GOLDEN_INLINE);

    // A scenario file: the same values as the inline one give the same
    // hash, whatever the file's comments.
    let dir = std::env::temp_dir().join(format!("roost-identity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plan_file = |scenario: &str| {
        std::fs::write(dir.join("arena.toml"), scenario).unwrap();
        std::fs::write(
            dir.join("plan.toml"),
            "version = 1\nname = \"inline\"\nreplicates = 3\n[base]\nticks = 2000\nscenario = \"arena.toml\"\n[axes]\ninformed = [0.0, 0.2]\n",
        )
        .unwrap();
        Plan::from_file(&dir.join("plan.toml")).unwrap()
    };
    assert_eq!(plan_file(SCENARIO).hash(), GOLDEN_INLINE);
    assert_eq!(plan_file(SCENARIO_RESTYLED).hash(), GOLDEN_INLINE);
    std::fs::remove_dir_all(&dir).unwrap();

    // A parameter axis on a preset arena, with comments.
    let axis = |comment: &str| {
        Plan::from_toml_str(&format!(
            "version = 1 {comment}\nname = \"axis\"\nreplicates = 2\n[base]\narena = \"I\" {comment}\nrobots = 20\n[axes]\n\"controller.a\" = [1.0, 2.6] {comment}\ninformed = [0.0, 0.5]\n"
        ))
        .unwrap()
    };
    assert_eq!(axis("").hash(), GOLDEN_AXIS);
    assert_eq!(axis("# note").hash(), GOLDEN_AXIS);
}

#[test]
fn the_stored_plan_text_reads_back_to_the_same_hash() {
    for plan in [
        inline_plan(SCENARIO, "# c"),
        Plan::preset("quick", Profile::Argos2018).unwrap(),
    ] {
        let back = Plan::from_toml_str(&plan.to_toml()).unwrap();
        assert_eq!(back.hash(), plan.hash());
    }
}

#[test]
fn stores_of_the_hash_before_it_was_canonical_are_recognised() {
    // The digest roost 0.1 gave this plan (of the scenario text as
    // written), which its stores carry: recognised, never equal to today's.
    let plan = inline_plan(SCENARIO, "");
    assert_eq!(plan.legacy_hash().as_deref(), Some(GOLDEN_INLINE_LEGACY));
    // Presets never had a scenario text: their hash did not change.
    assert_eq!(
        Plan::preset("quick", Profile::Paper).unwrap().legacy_hash(),
        None
    );
}

const GOLDEN_INLINE: &str = "435f6a74530464b8";
// Computed by roost at 58651bb, before the hash became canonical.
const GOLDEN_INLINE_LEGACY: &str = "bf0906fde2ebd1d9";
// The same as roost at 58651bb gave: a plan without scenario text kept its hash.
const GOLDEN_AXIS: &str = "52d0dd80b6d1fcdd";

/// A registered controller that accepts any parameters (identity only).
#[derive(Clone)]
struct Golden;

impl roost_core::Controller for Golden {
    type Robot = ();
    const SENSORS: roost_core::Sensors = roost_core::Sensors::NONE;
    fn name(&self) -> &str {
        "golden"
    }
    fn robot(&self, _: u32, _: roost_core::rng::Pcg32) {}
    fn step(&self, _: &mut (), _: &mut roost_core::Io<'_, '_, Self>) -> roost_core::Command {
        roost_core::Command::drive(roost_core::Motion::Still)
    }
    fn broadcast(&self, _: &()) -> roost_core::State {
        roost_core::State::RandomWalk
    }
}

#[test]
fn the_controller_is_part_of_the_canonical_scenario_and_the_default_is_left_out() {
    roost_core::registry::register_native("golden", |_| Ok(Golden)).unwrap();
    let base = "version = 1\nrobots = 20\narena = { preset = \"I\" }\n";
    let plain = roost_input::scenario::parse_scenario(base).unwrap();
    let text = roost_input::canonical::scenario(&plain);
    assert!(
        !text.lines().any(|l| l.starts_with("controller.")),
        "{text}"
    );
    let named = format!(
        "{base}[controller]\nname = \"golden\"\n[controller.params]\nwait = 20\nmode = \"fast\"\non = true\n"
    );
    let s = roost_input::scenario::parse_scenario(&named).unwrap();
    let text = roost_input::canonical::scenario(&s);
    let tail: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("controller."))
        .collect();
    assert_eq!(
        tail,
        [
            "controller.name = \"golden\"",
            "controller.params = [{ name = \"mode\", value = \"fast\" }, { name = \"on\", value = true }, { name = \"wait\", value = 20.0 }]",
        ]
    );
    // Written out and read back, the same scenario.
    let again = roost_input::scenario::parse_scenario(&roost_input::scenario::scenario_to_toml(&s))
        .unwrap();
    assert_eq!(again.controller, s.controller);
    // Two plans that differ only in the controller have different hashes,
    // so their stores never merge; the default's hash is the one it had
    // before controllers had names.
    let plan = |scenario: &str| {
        let text = format!(
            "version = 1\nname = \"p\"\nmaster_seed = 1\nreplicates = 2\n[base]\nscenario_toml = '''\n{scenario}'''\n[axes]\ninformed = [0.0, 0.5]\n"
        );
        roost_input::plan::Plan::from_toml_str(&text).unwrap()
    };
    let (a, b) = (plan(base), plan(&named));
    assert_ne!(a.hash(), b.hash());
    assert_eq!(
        a.runs()[0].key,
        b.runs()[0].key,
        "same keys: common random numbers"
    );
    assert_eq!(b.hash(), GOLDEN_CONTROLLER_PLAN);
}
/// The hash of the test plan above with controller `golden`.
const GOLDEN_CONTROLLER_PLAN: &str = "b37a8c2c5ca723fe";
