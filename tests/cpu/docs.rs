//! Tests: the README and its pages under `docs/` hold together. Every relative link and image
//! path names a file of the repository, every `#anchor` names a heading of its target, and the
//! README keeps the test command that `.ci/run` runs.
//!
//! Links are the markdown `[text](target)` and `![alt](target)` forms outside fenced code
//! blocks; web addresses are not followed (the tests run offline). Anchors are GitHub's: the
//! heading lower-cased, spaces as `-`, every other character but letters, digits, `-` and `_`
//! dropped.

use std::path::{Path, PathBuf};

/// The README and every page under `docs/`, in a fixed order.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![PathBuf::from("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir("docs")
        .expect("docs/ is missing")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

/// The lines of `text` outside fenced code blocks.
fn prose_lines(text: &str) -> Vec<&str> {
    let mut in_fence = false;
    let mut lines = Vec::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
        } else if !in_fence {
            lines.push(line);
        }
    }
    lines
}

/// Every link target `](target)` of `text`'s prose.
fn link_targets(text: &str) -> Vec<String> {
    let mut targets = Vec::new();
    for line in prose_lines(text) {
        let mut rest = line;
        while let Some(start) = rest.find("](") {
            let after = &rest[start + 2..];
            let Some(end) = after.find(')') else { break };
            targets.push(after[..end].to_string());
            rest = &after[end..];
        }
    }
    targets
}

/// GitHub's anchor of a heading's text.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of every heading in `text`.
fn anchors(text: &str) -> Vec<String> {
    prose_lines(text)
        .into_iter()
        .filter_map(|line| {
            let hashes = line.len() - line.trim_start_matches('#').len();
            (hashes > 0 && line[hashes..].starts_with(' ')).then(|| anchor(&line[hashes..]))
        })
        .collect()
}

#[test]
fn every_link_and_image_of_the_readme_and_docs_resolves() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let dir = page.parent().unwrap_or(Path::new(""));
        for target in link_targets(&text) {
            if target.starts_with("http://") || target.starts_with("https://") {
                continue;
            }
            checked += 1;
            let (path, fragment) = match target.split_once('#') {
                Some((path, fragment)) => (path, Some(fragment)),
                None => (target.as_str(), None),
            };
            let file = if path.is_empty() {
                page.clone()
            } else {
                dir.join(path)
            };
            if !file.exists() {
                broken.push(format!(
                    "{}: {target} (no file {})",
                    page.display(),
                    file.display()
                ));
                continue;
            }
            if let Some(fragment) = fragment {
                let target_text = std::fs::read_to_string(&file).unwrap_or_default();
                if !anchors(&target_text).iter().any(|a| a == fragment) {
                    broken.push(format!("{}: {target} (no such heading)", page.display()));
                }
            }
        }
    }
    assert!(
        checked > 20,
        "only {checked} links were found: the scan is broken"
    );
    assert!(broken.is_empty(), "broken links: {broken:#?}");
}

#[test]
fn the_readme_gives_the_test_command_that_ci_runs() {
    let ci = std::fs::read_to_string(".ci/run").unwrap();
    let readme = std::fs::read_to_string("README.md").unwrap();
    assert!(ci.lines().any(|l| l.trim() == "cargo test --release"));
    assert!(
        readme
            .lines()
            .any(|l| l.trim_start().starts_with("cargo test --release ")),
        "the README's quick start must give `cargo test --release`, the command .ci/run runs"
    );
}

#[test]
fn the_readme_stays_a_readme() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let lines = readme.lines().count();
    assert!(
        lines <= 300,
        "README.md has {lines} lines: results, formats and guides go under docs/"
    );
    assert!(
        readme.contains("```rust,no_run"),
        "the README's Rust snippet (compiled by src/lib.rs's readme_doctest) is gone"
    );
}
