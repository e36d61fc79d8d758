//! Compiles C programs against `include/minicell.h` with the system C
//! compiler (`$CC`, default `cc`), links them against the library cargo
//! just built, and runs them:
//!
//! * `tests/c/test.c` against the static library and against the shared
//!   library (and compiled as C++ when a C++ compiler is present, to check
//!   the header's `extern "C"` guards);
//! * the C code blocks of `docs/EMBEDDING.md`, concatenated.
//!
//! Where the library is: cargo builds every crate type of `minicell-ffi`
//! (`rlib`, `staticlib`, `cdylib`) in one `rustc` invocation before it
//! builds this test, into `target/<profile>/deps/` (named
//! `libminicell_ffi.{a,so}`: cargo adds no hash suffix to a package with a
//! `cdylib`), and only *sometimes* copies them up to `target/<profile>/`
//! (for a plain `cargo build`, not for a test's dependency). A stale copy
//! may therefore sit next to a fresh one, so [`library`] takes the most
//! recently written of the candidates in both places (hashed names too):
//! when a source changes, cargo rebuilds the unit this test links against,
//! which makes it the newest. No nested cargo call (it would block on the
//! build lock) and no build script are needed.

use std::path::{Path, PathBuf};
use std::process::Command;

fn manifest_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `target/<profile>/`, where cargo puts `libminicell_ffi.*`.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("deps directory");
    deps.parent().expect("profile directory").to_path_buf()
}

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("minicell-ffi-c");
    std::fs::create_dir_all(&d).expect("create the output directory");
    d
}

fn cc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".to_string())
}

/// The system libraries a Rust static library needs (`rustc --print native-static-libs`).
fn native_libs() -> &'static [&'static str] {
    if cfg!(target_os = "macos") {
        &["-lSystem", "-lc", "-lm"]
    } else {
        &["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl", "-lc"]
    }
}

fn library(ext: &str) -> PathBuf {
    let profile = profile_dir();
    let mut candidates = Vec::new();
    for dir in [profile.clone(), profile.join("deps")] {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let stem_ok = name == format!("libminicell_ffi.{ext}")
                || (name.starts_with("libminicell_ffi-") && name.ends_with(&format!(".{ext}")));
            if let (true, Ok(meta)) = (stem_ok, e.metadata()) {
                candidates.push((meta.modified().expect("file modification time"), e.path()));
            }
        }
    }
    candidates
        .into_iter()
        .max()
        .map(|(_, p)| p)
        .unwrap_or_else(|| panic!("no libminicell_ffi.{ext} under {}", profile.display()))
}

fn run(cmd: &mut Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run {cmd:?}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{what} failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
        out.status
    );
    print!("{stdout}");
    stdout
}

fn compile(compiler: &str, lang_flags: &[&str], source: &Path, exe: &Path, link: &[String]) {
    let mut cmd = Command::new(compiler);
    cmd.args(lang_flags)
        .args(["-Wall", "-Wextra", "-Werror", "-O1", "-I"])
        .arg(manifest_dir().join("include"))
        .arg(source)
        .args(["-x", "none"])
        .arg("-o")
        .arg(exe)
        .args(link);
    run(&mut cmd, &format!("compiling {}", source.display()));
}

fn static_link() -> Vec<String> {
    let mut v = vec![library("a").display().to_string()];
    v.extend(native_libs().iter().map(|s| s.to_string()));
    v
}

fn shared_link() -> Vec<String> {
    let ext = if cfg!(target_os = "macos") { "dylib" } else { "so" };
    let lib = library(ext);
    let dir = lib.parent().unwrap().display().to_string();
    // By path, not `-lminicell_ffi`: the newest copy may have a hashed name.
    vec![
        lib.display().to_string(),
        format!("-Wl,-rpath,{dir}"),
        "-lm".to_string(),
    ]
}

const C_FLAGS: &[&str] = &["-x", "c", "-std=c11", "-pedantic"];

#[test]
fn c_test_program_static() {
    let exe = out_dir().join("test_static");
    compile(
        &cc(),
        C_FLAGS,
        &manifest_dir().join("tests/c/test.c"),
        &exe,
        &static_link(),
    );
    let out = run(&mut Command::new(&exe), "tests/c/test.c (static)");
    assert!(out.contains("checks passed"));
}

#[test]
fn c_test_program_shared() {
    let exe = out_dir().join("test_shared");
    compile(
        &cc(),
        C_FLAGS,
        &manifest_dir().join("tests/c/test.c"),
        &exe,
        &shared_link(),
    );
    let out = run(&mut Command::new(&exe), "tests/c/test.c (shared)");
    assert!(out.contains("checks passed"));
}

/// `$CXX` (default `c++`), or `None` (and a note) if there is none: the
/// C++ checks are skipped on machines with only a C compiler.
fn cxx() -> Option<String> {
    let cxx = std::env::var("CXX").unwrap_or_else(|_| "c++".to_string());
    if Command::new(&cxx).arg("--version").output().is_err() {
        eprintln!("no C++ compiler `{cxx}`: skipping the C++ check");
        return None;
    }
    Some(cxx)
}

#[test]
fn c_test_program_as_cpp() {
    let Some(cxx) = cxx() else { return };
    let exe = out_dir().join("test_cpp");
    compile(
        &cxx,
        &["-x", "c++", "-std=c++11"],
        &manifest_dir().join("tests/c/test.c"),
        &exe,
        &static_link(),
    );
    run(&mut Command::new(&exe), "tests/c/test.c compiled as C++");
}

/// The code blocks of docs/EMBEDDING.md in language `lang`, concatenated.
fn guide_blocks(lang: &str) -> String {
    let doc = std::fs::read_to_string(manifest_dir().join("../docs/EMBEDDING.md")).expect("read docs/EMBEDDING.md");
    let fence = format!("```{lang}");
    let mut program = String::new();
    let mut inside = false;
    for line in doc.lines() {
        if inside {
            if line.trim_start().starts_with("```") {
                inside = false;
            } else {
                program.push_str(line);
                program.push('\n');
            }
        } else if line.trim() == fence {
            inside = true;
        }
    }
    assert!(
        program.contains("int main"),
        "docs/EMBEDDING.md has no complete {lang} program"
    );
    program
}

/// The C blocks of docs/EMBEDDING.md, in order, form one program.
#[test]
fn embedding_guide_c_program() {
    let src = out_dir().join("embedding_guide.c");
    std::fs::write(&src, guide_blocks("c")).unwrap();
    let exe = out_dir().join("embedding_guide");
    compile(&cc(), C_FLAGS, &src, &exe, &static_link());
    let out = run(&mut Command::new(&exe), "the C program of docs/EMBEDDING.md");
    assert!(out.contains("refused:"));
}

/// The C++ block of docs/EMBEDDING.md (the RAII wrapper).
#[test]
fn embedding_guide_cpp_program() {
    let Some(cxx) = cxx() else { return };
    let src = out_dir().join("embedding_guide.cpp");
    std::fs::write(&src, guide_blocks("cpp")).unwrap();
    let exe = out_dir().join("embedding_guide_cpp");
    compile(&cxx, &["-x", "c++", "-std=c++14"], &src, &exe, &static_link());
    let out = run(&mut Command::new(&exe), "the C++ program of docs/EMBEDDING.md");
    assert!(out.contains("refused:"));
}
