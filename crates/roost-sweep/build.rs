//! Records the git commit of the build (for the store's `sweep` table).
//! Missing git or a tarball build simply leaves it unknown.

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let git = root.join(".git");
    if git.join("HEAD").exists() {
        println!("cargo:rerun-if-changed={}", git.join("HEAD").display());
        println!(
            "cargo:rerun-if-changed={}",
            git.join("refs/heads").display()
        );
    }
    let out = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(&root)
        .output();
    if let Ok(o) = out {
        if o.status.success() {
            let commit = String::from_utf8_lossy(&o.stdout).trim().to_string();
            println!("cargo:rustc-env=ROOST_GIT_COMMIT={commit}");
        }
    }
}
