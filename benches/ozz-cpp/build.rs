//! Compiles ozz-animation's `SkinningJob` (`src/geometry/runtime/skinning_job.cc`, the
//! only ozz source it needs: the rest is inline in ozz's headers) and `shim.cc` from the
//! checkout in `$OZZ_DIR`, with ozz's native build flags, and sets `cfg(ozz_cpp)`.
//! Without `OZZ_DIR` it compiles nothing and the benchmark says so.
//!
//! Flags: `-std=c++17 -O3 -march=native -DNDEBUG` (plus what the `cc` crate always
//! passes: `-ffunction-sections -fdata-sections -fPIC -m64`); the exact command line is
//! passed to the binary, which prints it.

use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=OZZ_DIR");
    println!("cargo::rerun-if-env-changed=CXX");
    println!("cargo::rerun-if-env-changed=CXXFLAGS");
    println!("cargo::rerun-if-changed=shim.cc");
    println!("cargo::rustc-check-cfg=cfg(ozz_cpp)");
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let version = std::process::Command::new(rustc)
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|_| "unknown rustc".into());
    println!("cargo::rustc-env=OZZ_RUSTC_VERSION={version}");
    let Some(dir) = std::env::var_os("OZZ_DIR") else {
        return;
    };
    let dir = PathBuf::from(dir);
    let job = dir.join("src/geometry/runtime/skinning_job.cc");
    assert!(
        job.is_file(),
        "OZZ_DIR={} has no src/geometry/runtime/skinning_job.cc (point it at an ozz-animation checkout)",
        dir.display()
    );
    println!("cargo::rerun-if-changed={}", job.display());
    let mut build = cc::Build::new();
    build
        .cpp(true)
        .std("c++17")
        .opt_level(3)
        .flag("-march=native")
        .define("NDEBUG", None)
        .include(dir.join("include"))
        .warnings(false)
        .file(&job)
        .file("shim.cc");
    let compiler = build.get_compiler();
    let args: Vec<String> =
        compiler.args().iter().map(|a| a.to_string_lossy().into_owned()).collect();
    println!("cargo::rustc-env=OZZ_CXX={}", compiler.path().display());
    println!("cargo::rustc-env=OZZ_CXXFLAGS={}", args.join(" "));
    println!("cargo::rustc-env=OZZ_DIR_USED={}", dir.display());
    build.compile("ozz_skinning");
    println!("cargo::rustc-cfg=ozz_cpp");
}
