//! Keeps docs/EMBEDDING.md honest: its excerpts are verbatim copies of the
//! example sources, its scene examples parse, and its
//! API table lists every function of the header. (Its Rust blocks run as
//! doc tests of this crate, its C and C++ blocks in `tests/c_abi.rs`.)

use std::path::Path;

fn read(rel: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("read {}: {e}", p.display()))
}

fn guide() -> String {
    read("docs/EMBEDDING.md")
}

/// The lines between `// ANCHOR: name` and `// ANCHOR_END: name`, dedented.
fn anchor(source: &str, name: &str) -> String {
    let start = format!("// ANCHOR: {name}");
    let end = format!("// ANCHOR_END: {name}");
    let lines: Vec<&str> = source
        .lines()
        .skip_while(|l| l.trim() != start)
        .skip(1)
        .take_while(|l| l.trim() != end)
        .collect();
    assert!(!lines.is_empty(), "anchor `{name}` not found or empty");
    let indent = lines
        .iter()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.len() - l.trim_start().len())
        .min()
        .unwrap_or(0);
    lines
        .iter()
        .map(|l| {
            if l.len() >= indent {
                &l[indent..]
            } else {
                l.trim_start()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn excerpts_are_verbatim() {
    let doc = guide();
    let mut count = 0;
    let mut lines = doc.lines();
    while let Some(line) = lines.next() {
        let Some(spec) = line
            .trim()
            .strip_prefix("<!-- excerpt: ")
            .and_then(|s| s.strip_suffix(" -->"))
        else {
            continue;
        };
        let (file, name) = spec.split_once('#').expect("excerpt: PATH#ANCHOR");
        let fence = lines.next().expect("a code block after the excerpt marker");
        assert!(fence.starts_with("```"), "excerpt {spec}: no code block");
        let block: Vec<&str> = lines.by_ref().take_while(|l| !l.starts_with("```")).collect();
        let expected = anchor(&read(file), name);
        assert_eq!(
            block.join("\n"),
            expected,
            "docs/EMBEDDING.md excerpt {spec} differs from the source"
        );
        count += 1;
    }
    assert!(count >= 5, "expected the guide's excerpts, found {count}");
}

#[test]
fn scene_examples_parse() {
    // the guide's TOML scenes are scenes the C ABI accepts
    let doc = guide();
    let mut lines = doc.lines();
    let mut n = 0;
    while lines.by_ref().any(|l| l.trim() == "```toml") {
        let block: Vec<&str> = lines.by_ref().take_while(|l| !l.starts_with("```")).collect();
        let text = block.join("\n");
        if !text.contains("[mesh]") {
            continue; // a Cargo manifest, not a scene
        }
        minicell_ffi::scene::parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        n += 1;
    }
    assert!(n >= 1, "no TOML scene in docs/EMBEDDING.md");
}

#[test]
fn api_table_lists_every_function() {
    let doc = guide();
    let header = read("ffi/include/minicell.h");
    let mut n = 0;
    for line in header.lines() {
        let Some(pos) = line.find("minicell_") else { continue };
        let rest = &line[pos..];
        let Some(paren) = rest.find('(') else { continue };
        let name = &rest[..paren];
        if line.starts_with(' ') || line.starts_with('/') || name.contains(' ') {
            continue; // comments and continuation lines
        }
        assert!(
            doc.contains(&format!("`{name}`")),
            "{name} missing from the API table of docs/EMBEDDING.md"
        );
        n += 1;
    }
    assert!(n >= 30, "found only {n} functions in the header");
}
