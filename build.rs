//! Build script: records the commit the binary was built from, so that every benchmark and every
//! poses.json can be tied to the code that produced it. (The Vulkan engine's GLSL compilation will
//! live here too.)

use std::process::Command;

fn main() {
    let commit = Command::new("git")
        .args(["describe", "--always", "--dirty", "--abbrev=10"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=VK_POSETRACK_COMMIT={commit}");
    // Re-run when HEAD or the index moves (new commit, staged change).
    for p in [".git/HEAD", ".git/index"] {
        if std::path::Path::new(p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
}
