//! Every file a command writes goes through the output guard: a table of
//! every writing flag of every subcommand, checked against the commands'
//! own `--help` (so that a new path flag must be classified here), each
//! flag run against a results store, copies of `/dev/null` and `/dev/full`
//! made with mknod, and a FIFO. Nothing may be replaced or hang.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use crate::{roost_cmd, scratch};

/// What a flag's value names.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    /// A file the command writes.
    File,
    /// A folder the command writes files into.
    Folder,
    /// A results store the command writes (created, or resumed).
    Store,
}

/// Every writing flag: (subcommand words, flag, what it names, the other
/// arguments that make the command otherwise valid and quick; `{dir}` is
/// a scratch folder with a plan `plan.toml` and a store `s.sqlite`).
const OUTPUTS: &[(&str, &str, Target, &str)] = &[
    (
        "run",
        "--series",
        Target::File,
        "--arena 1 --robots 5 --ticks 20",
    ),
    (
        "run",
        "--record",
        Target::File,
        "--arena 1 --robots 5 --ticks 20",
    ),
    (
        "render",
        "--out",
        Target::File,
        "--arena 1 --robots 5 --ticks 20",
    ),
    (
        "render",
        "--frames",
        Target::Folder,
        "--arena 1 --robots 5 --ticks 20 --out {dir}/r.gif",
    ),
    (
        "paper",
        "--out",
        Target::Folder,
        "--quick --runs 1 --ticks 10",
    ),
    ("study", "--out", Target::Folder, "--plan {dir}/plan.toml"),
    (
        "report",
        "--out",
        Target::Folder,
        "--store {dir}/s.sqlite --no-ode",
    ),
    (
        "compare",
        "--out",
        Target::Folder,
        "--store {dir}/s.sqlite --reference {dir}/ref.jsonl",
    ),
    (
        "calibrate",
        "--out",
        Target::Folder,
        "--screen-runs 1 --refine-runs 1 --confirm-runs 1 --ticks 10",
    ),
    (
        "export",
        "--out",
        Target::File,
        "--store {dir}/s.sqlite --format csv",
    ),
    (
        "slurm",
        "--store-dir",
        Target::Folder,
        "--plan {dir}/plan.toml --shards 2",
    ),
    ("ode bifurcation", "--out", Target::Folder, ""),
    (
        "ode fold-curve",
        "--out",
        Target::Folder,
        "--vary gamma --from 100 --to 2000 --points 5",
    ),
    (
        "ode integrate",
        "--out",
        Target::File,
        "--rho 0.1 --from 0.1,0.1 --until 10",
    ),
    (
        "ode fit",
        "--out",
        Target::Folder,
        "--store {dir}/s.sqlite --bootstrap 0",
    ),
    (
        "ode compare",
        "--out",
        Target::Folder,
        "--store {dir}/s.sqlite --bootstrap 0",
    ),
    ("sweep", "--store", Target::Store, "--plan {dir}/plan.toml"),
    ("merge", "--out", Target::Store, "{dir}/s.sqlite"),
];

/// Path flags that are only read.
const INPUTS: &[(&str, &str)] = &[
    ("run", "--scenario"),
    ("view", "--scenario"),
    ("view", "--replay"),
    ("render", "--scenario"),
    ("study", "--plan"),
    ("report", "--store"),
    ("compare", "--store"),
    ("compare", "--reference"),
    ("calibrate", "--target"),
    ("sweep", "--plan"),
    ("export", "--store"),
    ("slurm", "--plan"),
    ("ode fit", "--store"),
    ("ode compare", "--store"),
];

const SUBCOMMANDS: &[&str] = &[
    "run",
    "view",
    "render",
    "paper",
    "study",
    "report",
    "compare",
    "calibrate",
    "bench",
    "sweep",
    "export",
    "merge",
    "slurm",
    "ode bifurcation",
    "ode equilibria",
    "ode integrate",
    "ode fold-curve",
    "ode fit",
    "ode compare",
];

fn words(s: &str) -> Vec<String> {
    s.split_whitespace().map(str::to_string).collect()
}

/// The flags of `sub` whose value is a path, from its `--help`.
fn path_flags(sub: &str) -> Vec<String> {
    let mut args = words(sub);
    args.push("--help".into());
    let out = Command::new(env!("CARGO_BIN_EXE_roost"))
        .args(&args)
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&out.stdout).to_string();
    help.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let flag = l.strip_prefix("--")?.split([' ', '=']).next()?;
            let value = l.split_once('<')?.1.split('>').next()?;
            let pathy = value
                .split(|c: char| !c.is_ascii_alphanumeric())
                .any(|w| ["FILE", "DIR", "PATH"].contains(&w));
            pathy.then(|| format!("--{flag}"))
        })
        .collect()
}

#[test]
fn every_path_flag_of_every_subcommand_is_classified() {
    for sub in SUBCOMMANDS {
        for flag in path_flags(sub) {
            let known = OUTPUTS.iter().any(|(s, f, _, _)| s == sub && *f == flag)
                || INPUTS.iter().any(|(s, f)| s == sub && *f == flag);
            assert!(
                known,
                "roost {sub} {flag} names a path: add it to OUTPUTS (and the guard) or INPUTS in tests/cli/guard.rs"
            );
        }
    }
    // And the table names only flags that exist.
    for (sub, flag, _, _) in OUTPUTS {
        assert!(
            path_flags(sub).contains(&flag.to_string()),
            "roost {sub} has no {flag}"
        );
    }
}

/// A scratch folder with a small store, its plan and a reference file.
fn fixtures(name: &str) -> PathBuf {
    let d = scratch("guard", name);
    let plan = d.join("plan.toml");
    std::fs::write(
        &plan,
        "version = 1\nreplicates = 2\n[base]\nprofile = \"argos-2018\"\nrobots = 20\nticks = 200\nsample_every = 100\n[axes]\ninformed = [0.0, 0.5]\n",
    )
    .unwrap();
    let o = roost_cmd(&[
        "sweep",
        "--plan",
        plan.to_str().unwrap(),
        "--store",
        d.join("s.sqlite").to_str().unwrap(),
        "--quiet",
    ])
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    d
}

/// Runs `roost <sub> <flag> <target> <rest>` with a deadline: a command
/// that blocks (on a FIFO) fails the test instead of hanging it.
fn run(sub: &str, flag: &str, target: &Path, rest: &str, dir: &Path) -> (Option<i32>, String) {
    let mut args = words(sub);
    args.push(flag.into());
    args.push(target.display().to_string());
    args.extend(words(&rest.replace("{dir}", dir.to_str().unwrap())));
    let mut child = Command::new(env!("CARGO_BIN_EXE_roost"))
        .args(&args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code(), err);
        }
        if t.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("roost {} hung on {}", args.join(" "), target.display());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A device node like `/dev/null` (1, 3) or `/dev/full` (1, 7), or `None`
/// where mknod is not allowed (not root).
fn device(at: &Path, minor: u32) -> Option<PathBuf> {
    let ok = Command::new("mknod")
        .args([at.to_str().unwrap(), "c", "1", &minor.to_string()])
        .status()
        .is_ok_and(|s| s.success());
    ok.then(|| at.to_path_buf())
}

fn fifo(at: &Path) -> PathBuf {
    assert!(Command::new("mkfifo").arg(at).status().unwrap().success());
    at.to_path_buf()
}

#[test]
fn no_writing_flag_replaces_a_store_a_device_or_a_fifo() {
    let d = fixtures("targets");
    // A reference of the store's set-up (the committed ARGoS set-up of
    // arena I, N = 20, for 200 ticks).
    let committed = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/argos/I-N20-rho0.jsonl"
    );
    let header = std::fs::read_to_string(committed)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .replace("\"ticks\": 100000", "\"ticks\": 200");
    std::fs::write(
        d.join("ref.jsonl"),
        format!("{header}\n{{\"seed\": 1, \"phi_b\": 0.0, \"phi_w\": 0.0, \"first_tick_over_90\": null, \"final_counts\": [0, 0]}}\n"),
    )
    .unwrap();
    let store_bytes = std::fs::read(d.join("s.sqlite")).unwrap();
    let mut devices_checked = 0;
    for (k, (sub, flag, kind, rest)) in OUTPUTS.iter().enumerate() {
        let what = format!("roost {sub} {flag}");
        // The other arguments are valid: a fresh target is not refused as
        // bad input (a fit may still fail to converge on so few runs).
        let fresh = match kind {
            Target::File => d.join(format!("fresh-{k}.out")),
            Target::Folder => d.join(format!("fresh-{k}")),
            Target::Store => d.join(format!("fresh-{k}.sqlite")),
        };
        let (code, err) = run(sub, flag, &fresh, rest, &d);
        assert!(
            matches!(code, Some(0 | 1)),
            "{what} with a fresh target: exit {code:?}: {err}"
        );
        // A results store (a copy of one) as the target.
        if *kind != Target::Store {
            let copy = d.join(format!("copy-{k}.sqlite"));
            std::fs::copy(d.join("s.sqlite"), &copy).unwrap();
            let (code, err) = run(sub, flag, &copy, rest, &d);
            assert_eq!(code, Some(2), "{what} onto a store: {err}");
            assert_eq!(
                std::fs::read(&copy).unwrap(),
                store_bytes,
                "{what} changed the store"
            );
        }
        // Copies of /dev/null and /dev/full, and a FIFO.
        for (name, minor) in [("null", 3), ("full", 7)] {
            let Some(dev) = device(&d.join(format!("{name}-{k}")), minor) else {
                continue;
            };
            devices_checked += 1;
            let (code, err) = run(sub, flag, &dev, rest, &d);
            assert_eq!(code, Some(2), "{what} onto a copy of /dev/{name}: {err}");
            let t = std::fs::symlink_metadata(&dev).unwrap().file_type();
            assert!(
                t.is_char_device(),
                "{what} replaced the device node /dev/{name}"
            );
        }
        let pipe = fifo(&d.join(format!("fifo-{k}")));
        let (code, err) = run(sub, flag, &pipe, rest, &d);
        assert_eq!(code, Some(2), "{what} onto a FIFO: {err}");
        assert!(
            std::fs::symlink_metadata(&pipe)
                .unwrap()
                .file_type()
                .is_fifo(),
            "{what} replaced the FIFO"
        );
    }
    // As root (CI) every flag met the device nodes.
    if unsafe_is_root() {
        assert_eq!(devices_checked, 2 * OUTPUTS.len());
    }
    // The store the fixtures made is as it was.
    assert_eq!(std::fs::read(d.join("s.sqlite")).unwrap(), store_bytes);
}

fn unsafe_is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false)
}

#[test]
fn the_real_dev_null_and_dev_full_survive_every_file_flag() {
    // Not copies: the machine's own nodes (the guard refuses them before
    // any write, so this is safe where it passes).
    let d = fixtures("real-devices");
    for (sub, flag, kind, rest) in OUTPUTS.iter().filter(|o| o.2 == Target::File) {
        for dev in ["/dev/null", "/dev/full"] {
            let (code, err) = run(sub, flag, Path::new(dev), rest, &d);
            assert_eq!(code, Some(2), "roost {sub} {flag} {dev} ({kind:?}): {err}");
            assert!(err.contains("a device"), "{err}");
            let t = std::fs::symlink_metadata(dev).unwrap().file_type();
            assert!(
                t.is_char_device(),
                "{dev} was replaced by roost {sub} {flag}"
            );
        }
    }
}
