//! Records the git commit rendeq is built from (`RENDEQ_COMMIT`), for the
//! reports and the version that must name their build (`rendeq --version`,
//! `rendeq bench`); `unknown` outside a git checkout, with `-dirty` when
//! tracked files differ from that commit. And lists the bundled scenes'
//! files for `src/bundled.rs`, so `validate` and `bench` need no checkout.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let mut commit = git(&["rev-parse", "--short=9", "HEAD"]).unwrap_or_else(|| "unknown".into());
    if git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty()) {
        commit.push_str("-dirty");
    }
    println!("cargo:rustc-env=RENDEQ_COMMIT={commit}");
    // rebuild when HEAD moves: the HEAD file (a branch switch) and the ref it names (a commit)
    if let Some(head) = git(&["rev-parse", "--git-path", "HEAD"]) {
        println!("cargo:rerun-if-changed={head}");
    }
    if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"])
        && let Some(path) = git(&["rev-parse", "--git-path", &r])
    {
        println!("cargo:rerun-if-changed={path}");
    }
    // and when the sources change, which may make the tree dirty or clean
    for dir in ["build.rs", "src", "Cargo.toml", "Cargo.lock", "scenes"] {
        println!("cargo:rerun-if-changed={dir}");
    }
    write_bundled_scenes();
}

/// Writes the generated source into cargo's output directory (`OUT_DIR`):
/// every file under `scenes/`, by its path relative to it, as `include_bytes!`.
fn write_bundled_scenes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files = Vec::new();
    collect(&root, &mut files);
    files.sort();
    let mut out = String::from("pub const FILES: &[(&str, &[u8])] = &[\n");
    for f in &files {
        let rel = f.strip_prefix(&root).expect("under scenes/");
        let rel = rel.to_string_lossy().replace('\\', "/");
        out += &format!(
            "    ({rel:?}, include_bytes!({:?})),\n",
            f.display().to_string()
        );
    }
    out += "];\n";
    let dest = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::write(dest.join("bundled_scenes.rs"), out).expect("OUT_DIR is writable");
}

fn collect(dir: &Path, files: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for e in entries {
        let path = e.expect("a directory entry").path();
        if path.is_dir() {
            collect(&path, files);
        } else {
            files.push(path);
        }
    }
}
