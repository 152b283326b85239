//! Build script: compiles the GLSL compute shaders in `glsl/` to SPIR-V with `glslc` (shaderc's own
//! compiler; README, "Shaders", says why this way), writes the shared GLSL headers (the engine's and the
//! segmentation's) from `src/vulkan/abi.rs`, and records the commit the binary was built from.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "src/vulkan/abi.rs"]
#[allow(dead_code)]
mod abi;
#[path = "src/shared.rs"]
#[allow(dead_code)]
mod shared;

fn main() {
    record_commit();
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::write(out.join("layout.glsl"), abi::glsl_header()).expect("write layout.glsl");
    std::fs::write(out.join("segment_layout.glsl"), abi::segment_glsl_header()).expect("write segment_layout.glsl");
    println!("cargo:rerun-if-changed=src/vulkan/abi.rs");
    println!("cargo:rerun-if-changed=src/shared.rs");
    println!("cargo:rerun-if-changed=glsl");
    println!("cargo:rerun-if-env-changed=GLSLC");
    let glslc = std::env::var("GLSLC").unwrap_or_else(|_| "glslc".into());
    for dir in [Path::new("glsl"), Path::new("glsl/shared")] {
        for e in std::fs::read_dir(dir).expect("read glsl/") {
            println!("cargo:rerun-if-changed={}", e.expect("dir entry").path().display());
        }
    }
    let mut shaders: Vec<PathBuf> = std::fs::read_dir("glsl")
        .expect("read glsl/")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "comp"))
        .collect();
    shaders.sort();
    let mut failed = false;
    for src in &shaders {
        let spv = out.join(src.file_stem().expect("file name")).with_extension("spv");
        let result = Command::new(&glslc)
            .args(["--target-env=vulkan1.1", "-O", "-Werror", "-Iglsl/shared"])
            .arg(format!("-I{}", out.display()))
            .arg(src)
            .arg("-o")
            .arg(&spv)
            .output();
        match result {
            Err(e) => {
                eprintln!(
                    "error: cannot run `{glslc}` ({e}). The Vulkan backend's shaders are compiled by glslc: install it \
                     (Debian/Ubuntu: `apt install glslc`; or the LunarG Vulkan SDK), or point GLSLC at it."
                );
                std::process::exit(1);
            }
            // glslc prints `file:line: error: ...`, which cargo shows as is.
            Ok(o) if !o.status.success() => {
                eprint!("{}", String::from_utf8_lossy(&o.stderr));
                failed = true;
            }
            Ok(_) => {}
        }
    }
    if failed {
        eprintln!("error: shader compilation failed (messages above, as file:line)");
        std::process::exit(1);
    }
}

fn record_commit() {
    let commit = Command::new("git")
        .args(["describe", "--always", "--dirty", "--abbrev=10"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=VK_POSETRACK_COMMIT={commit}");
    // Re-run when HEAD or the index moves (new commit, staged change), and when the sources do:
    // an edit after a clean build must make the binary say `-dirty`.
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    for p in [".git/HEAD", ".git/index"] {
        if Path::new(p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
}
