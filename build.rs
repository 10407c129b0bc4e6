//! Records the git commit in the binary, for the metadata of every output
//! file; and, when `GEARSCAN_EMBED_V4` names an x86-64-v4 build of gearscan
//! (`scripts/build_release.sh`), embeds that executable so that the binary
//! can run it on CPUs with AVX-512 (`src/dispatch.rs`).

use std::path::Path;

fn main() {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .and_then(|o| String::from_utf8(o.stdout).ok())
            .map(|s| s.trim().to_string())
    };
    let commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=GEARSCAN_COMMIT={commit}");
    // Asked of git, not `.git/HEAD`: in a worktree `.git` is a file, and a
    // path that does not exist makes cargo re-run this script every build.
    for file in ["HEAD", "refs/heads"] {
        if let Some(p) = git(&["rev-parse", "--git-path", file]).filter(|p| Path::new(p).exists()) {
            println!("cargo:rerun-if-changed={p}");
        }
    }

    println!("cargo::rustc-check-cfg=cfg(gearscan_embedded_v4)");
    println!("cargo:rerun-if-env-changed=GEARSCAN_EMBED_V4");
    if let Some(image) = std::env::var_os("GEARSCAN_EMBED_V4").filter(|v| !v.is_empty()) {
        let image = Path::new(&image);
        let image = image.canonicalize().unwrap_or_else(|e| {
            panic!("GEARSCAN_EMBED_V4={}: {e}", image.display());
        });
        let path = image.to_str().expect("GEARSCAN_EMBED_V4 is valid UTF-8");
        println!("cargo:rerun-if-changed={path}");
        println!("cargo:rustc-env=GEARSCAN_EMBED_V4_PATH={path}");
        println!("cargo:rustc-cfg=gearscan_embedded_v4");
    }
}
