//! Tests: the limits of the house (issue 21) hold for every change after it. The filter step
//! is a short list of named phases, `Tracker` holds few fields (new state lives in the phase
//! structs), few functions reach 100 lines, the imports of `src/` draw no circle and none
//! runs up the layers (the README's own limit is checked in `docs.rs`).
//!
//! How it is measured, as the issue defines it:
//! - a function's length runs from its `fn` line to its closing brace (after `cargo fmt`), by
//!   a brace counter that skips comments and strings;
//! - a module is a file (`src/a/b.rs` is `a/b`, `src/a/mod.rs` is `a`); every path a file
//!   names from `crate::`, `super::` or `self::` (in `use` lines, groups included, and in
//!   code) is an edge to the deepest module the path reaches, through the `pub use`
//!   re-exports of folder modules (`crate::filter::Tracker` is `filter/tracker`);
//! - a circle is a set of modules each of which reaches the others (a strongly connected
//!   component); an import runs up the layers when it goes from a module of a lower floor of
//!   [`LAYERS`] to one of a higher floor.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The floors of the crate, lowest first: a module imports from its own floor and below.
const LAYERS: [&[&str]; 12] = [
    &["error", "limits", "pose", "model", "time"],
    &["mesh"],
    &["hand", "object"],
    &["distance"],
    &["weigh"],
    &["filter"],
    &["sim"],
    &["io"],
    &["eval"],
    &["plot"],
    &["assets_gen", "output"],
    &["cli", "lib", "main"],
];

/// At most this many functions of 100 lines or more in `src/`.
const MAX_LONG_FUNCTIONS: usize = 6;
/// `Tracker::step` at most this long.
const MAX_STEP_LINES: usize = 80;
/// `Tracker` at most this many fields.
const MAX_TRACKER_FIELDS: usize = 15;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// A line with its string and char literals emptied and its `//` comment cut.
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' => {
                out.push('"');
                while let Some(d) = chars.next() {
                    match d {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => {}
                    }
                }
                out.push('"');
            }
            '\'' => {
                // A char literal ('x', '\n', '{') or a lifetime ('a): skip only literals.
                let rest: String = chars.clone().take(3).collect();
                let literal = rest.starts_with('\\') || rest.chars().nth(1) == Some('\'');
                if literal {
                    for d in chars.by_ref() {
                        if d == '\'' {
                            break;
                        }
                    }
                    out.push_str("''");
                } else {
                    out.push('\'');
                }
            }
            '/' if chars.peek() == Some(&'/') => break,
            _ => out.push(c),
        }
    }
    out
}

/// The name after `fn` on a line that starts a function, if it does.
fn function_name(line: &str) -> Option<String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let at = words.iter().position(|w| *w == "fn")?;
    let before_ok = words[..at].iter().all(|w| {
        matches!(*w, "pub" | "const" | "async" | "unsafe" | "extern") || w.starts_with("pub(")
    });
    let name: String = words
        .get(at + 1)?
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    (before_ok && !name.is_empty()).then_some(name)
}

/// Every function of `text` as (name, first line (1-based), length in lines).
fn function_lengths(text: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<String> = text.lines().map(code_of).collect();
    let mut out = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let Some(name) = function_name(line) else {
            continue;
        };
        let (mut depth, mut opened) = (0i64, false);
        for (j, l) in lines.iter().enumerate().skip(start) {
            if !opened && l.contains(';') && !l.contains('{') {
                break; // a declaration without a body
            }
            let (open, close) = (l.matches('{').count(), l.matches('}').count());
            depth += open as i64 - close as i64;
            opened |= open > 0;
            if opened && depth <= 0 {
                out.push((name, start + 1, j - start + 1));
                break;
            }
        }
    }
    out
}

/// Functions of `src/` of at least `lines` lines, as "length file:line name".
fn long_functions(lines: usize) -> Vec<String> {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let mut long = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let rel = file.strip_prefix(root()).unwrap().display().to_string();
        for (name, line, length) in function_lengths(&text) {
            if length >= lines {
                long.push(format!("{length} {rel}:{line} {name}"));
            }
        }
    }
    long
}

/// The source without comments (line and block).
fn without_comments(text: &str) -> String {
    let lines: Vec<String> = text.lines().map(code_of).collect();
    let mut joined = lines.join("\n");
    while let Some(start) = joined.find("/*") {
        let end = joined[start..]
            .find("*/")
            .map_or(joined.len(), |e| start + e + 2);
        joined.replace_range(start..end, "");
    }
    joined
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Parses a path tail at `s` (after a `::`): `a::b::C`, `a::{b, c::d}`, `{x, y}`; appends
/// every full path (prefix + segments) to `out`; returns the bytes consumed.
fn parse_tail(s: &str, prefix: &[String], out: &mut Vec<Vec<String>>) -> usize {
    let mut path = prefix.to_vec();
    let mut i = 0;
    let b = s.as_bytes();
    loop {
        while i < b.len() && (b[i] as char).is_whitespace() {
            i += 1;
        }
        if i < b.len() && b[i] == b'{' {
            i += 1;
            loop {
                i += parse_tail(&s[i..], &path, out);
                while i < b.len() && (b[i] as char).is_whitespace() {
                    i += 1;
                }
                match b.get(i) {
                    Some(b',') => i += 1,
                    Some(b'}') => return i + 1,
                    _ => return i,
                }
            }
        }
        let start = i;
        while i < b.len() && is_ident(b[i] as char) {
            i += 1;
        }
        if i == start {
            if path.len() > prefix.len() || !prefix.is_empty() {
                out.push(path);
            }
            return i;
        }
        let segment = &s[start..i];
        if segment != "self" || path.is_empty() {
            path.push(segment.to_string());
        }
        if s[i..].starts_with("::") {
            i += 2;
        } else {
            out.push(path);
            return i;
        }
    }
}

/// Every `crate::`, `super::` or `self::` path named in `code`, groups expanded.
fn named_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let b = code.as_bytes();
    for kind in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(at) = code[from..].find(kind) {
            let at = from + at;
            from = at + kind.len();
            if at > 0 && (is_ident(b[at - 1] as char) || b[at - 1] == b':') {
                continue;
            }
            let head = vec![kind.trim_end_matches(':').to_string()];
            parse_tail(&code[from..], &head, &mut out);
        }
    }
    out
}

/// One module of the import graph.
struct Module {
    /// Whether it is a folder's `mod.rs` (or the crate root).
    folder: bool,
    /// Its code, comments removed.
    code: String,
    /// Names it re-exports from its children (`pub use child::...::Name`): name -> child.
    reexports: BTreeMap<String, String>,
}

/// The `pub use` re-exports of a folder module: exported name -> child module name.
fn reexports(code: &str) -> BTreeMap<String, String> {
    let mut map = BTreeMap::new();
    for statement in code.split(';') {
        let s = statement.trim();
        let Some(rest) = s
            .strip_prefix("pub use ")
            .or_else(|| s.strip_prefix("pub(crate) use "))
        else {
            continue;
        };
        let rest = rest.trim().trim_start_matches("self::");
        let mut paths = Vec::new();
        parse_tail(rest, &[], &mut paths);
        for path in paths {
            if let (Some(child), Some(name)) = (path.first(), path.last()) {
                map.insert(name.clone(), child.clone());
            }
        }
    }
    map
}

/// The import graph of the `.rs` files under `src`: module name -> the modules it imports.
fn import_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut modules: BTreeMap<Vec<String>, Module> = BTreeMap::new();
    for file in &files {
        let rel = file.strip_prefix(src).unwrap().with_extension("");
        let mut name: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into()).collect();
        let folder = name.last().is_some_and(|n| n == "mod");
        if folder {
            name.pop();
        }
        let code = without_comments(&std::fs::read_to_string(file).unwrap());
        let reexports = if folder {
            reexports(&code)
        } else {
            BTreeMap::new()
        };
        modules.insert(
            name,
            Module {
                folder,
                code,
                reexports,
            },
        );
    }
    let resolve = |here: &[String], path: &[String]| -> Option<Vec<String>> {
        let mut full: Vec<String> = match path[0].as_str() {
            "crate" => Vec::new(),
            "super" => here[..here.len().saturating_sub(1)].to_vec(),
            _ => here.to_vec(),
        };
        let mut rest = &path[1..];
        while rest.first().is_some_and(|s| s == "super") {
            full.pop();
            rest = &rest[1..];
        }
        full.extend(rest.iter().cloned());
        let mut at = (1..=full.len())
            .rev()
            .find(|&i| modules.contains_key(&full[..i]))?;
        // Through re-exports: `filter::Tracker` is `filter/tracker`.
        while let Some(child) = full
            .get(at)
            .and_then(|name| modules[&full[..at]].reexports.get(name))
        {
            let mut inner = full[..at].to_vec();
            inner.push(child.clone());
            if !modules.contains_key(&inner) {
                break;
            }
            full.splice(at..at, [child.clone()]);
            at += 1;
            if !modules[&full[..at]].folder {
                break;
            }
        }
        Some(full[..at].to_vec())
    };
    let mut graph = BTreeMap::new();
    for (name, module) in &modules {
        let mut edges = BTreeSet::new();
        for path in named_paths(&module.code) {
            if let Some(target) = resolve(name, &path) {
                // A folder module and its own children are one unit.
                let inside = target.starts_with(name) && module.folder;
                let outside_in = name.starts_with(&target) && modules[&target].folder;
                if target != *name && !inside && !outside_in {
                    edges.insert(target.join("/"));
                }
            }
        }
        graph.insert(name.join("/"), edges);
    }
    graph
}

/// The strongly connected components of more than one module (Tarjan).
fn circles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'a> {
        graph: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        found: Vec<Vec<String>>,
    }
    fn visit<'a>(v: &'a str, st: &mut State<'a>) {
        let i = st.index.len();
        st.index.insert(v, i);
        st.low.insert(v, i);
        st.stack.push(v);
        st.on_stack.insert(v);
        for w in st.graph.get(v).into_iter().flatten() {
            let w = w.as_str();
            if !st.index.contains_key(w) {
                visit(w, st);
                let low = st.low[v].min(st.low[w]);
                st.low.insert(v, low);
            } else if st.on_stack.contains(w) {
                let low = st.low[v].min(st.index[w]);
                st.low.insert(v, low);
            }
        }
        if st.low[v] == st.index[v] {
            let mut component = Vec::new();
            while let Some(w) = st.stack.pop() {
                st.on_stack.remove(w);
                component.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                st.found.push(component);
            }
        }
    }
    let mut st = State {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        found: Vec::new(),
    };
    for v in graph.keys() {
        if !st.index.contains_key(v.as_str()) {
            visit(v, &mut st);
        }
    }
    st.found
}

/// Imports from a lower floor to a higher one, as "from -> to".
fn upward_imports(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    let floor = |module: &str| {
        let top = module.split('/').next().unwrap();
        LAYERS.iter().position(|names| names.contains(&top))
    };
    let mut up = Vec::new();
    for (from, targets) in graph {
        for to in targets {
            if let (Some(a), Some(b)) = (floor(from), floor(to)) {
                if b > a {
                    up.push(format!("{from} -> {to}"));
                }
            }
        }
    }
    up
}

#[test]
fn house_no_import_circle_and_none_up_the_layers() {
    let graph = import_graph(&root().join("src"));
    assert!(
        graph.len() > 100,
        "the graph holds every module: {}",
        graph.len()
    );
    let tops: BTreeSet<&str> = graph.keys().map(|m| m.split('/').next().unwrap()).collect();
    for top in tops {
        assert!(
            LAYERS.iter().any(|names| names.contains(&top)),
            "module '{top}' has no floor in LAYERS: place it"
        );
    }
    let found = circles(&graph);
    let up = upward_imports(&graph);
    assert!(found.is_empty(), "import circles: {found:?}");
    assert!(up.is_empty(), "imports up the layers: {up:?}");
}

#[test]
fn house_few_long_functions() {
    let long = long_functions(100);
    assert!(
        long.len() <= MAX_LONG_FUNCTIONS,
        "{} functions of 100 lines or more (at most {MAX_LONG_FUNCTIONS}):\n{}",
        long.len(),
        long.join("\n")
    );
}

#[test]
fn house_tracker_step_is_short_and_tracker_small() {
    let text = std::fs::read_to_string(root().join("src/filter/tracker.rs")).unwrap();
    let step = function_lengths(&text)
        .into_iter()
        .find(|(name, _, _)| name == "step")
        .expect("Tracker::step is in src/filter/tracker.rs");
    assert!(
        step.2 <= MAX_STEP_LINES,
        "Tracker::step has {} lines",
        step.2
    );
    let start = text
        .find("pub struct Tracker {")
        .expect("Tracker is defined in src/filter/tracker.rs");
    let body = &text[start..start + text[start..].find("\n}").unwrap()];
    let fields = body
        .lines()
        .skip(1)
        .map(code_of)
        .filter(|l| l.starts_with("    ") && !l.starts_with("     ") && l.contains(':'))
        .count();
    assert!(
        fields <= MAX_TRACKER_FIELDS,
        "Tracker has {fields} fields (at most {MAX_TRACKER_FIELDS})"
    );
}

/// The measures themselves can fail: a circle, an upward import, a long function and a
/// re-exported name are all seen in a small made-up crate.
#[test]
fn house_measures_see_what_they_measure() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("house");
    let _ = std::fs::remove_dir_all(&dir);
    let write = |rel: &str, text: &str| {
        let path = dir.join(rel);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    };
    write("lib.rs", "pub mod mesh;\npub mod weigh;\n");
    write("mesh/mod.rs", "pub mod a;\npub mod b;\npub use a::Thing;\n");
    write(
        "mesh/a.rs",
        "use super::b::f; // crate::weigh::X in a comment\n",
    );
    write(
        "mesh/b.rs",
        "use super::{a::Other, c};\nfn g() { let s = \"crate::weigh::Y\"; }\n",
    );
    write("weigh/mod.rs", "use crate::mesh::Thing;\n");
    write("weigh/low.rs", "");
    let graph = import_graph(&dir);
    assert_eq!(graph["mesh/a"], BTreeSet::from(["mesh/b".to_string()]));
    assert_eq!(graph["mesh/b"], BTreeSet::from(["mesh/a".to_string()]));
    assert_eq!(graph["weigh"], BTreeSet::from(["mesh/a".to_string()]));
    assert_eq!(
        circles(&graph),
        vec![vec!["mesh/a".to_string(), "mesh/b".to_string()]]
    );
    assert!(upward_imports(&graph).is_empty());
    write("mesh/b.rs", "use crate::weigh::low;\n");
    let graph = import_graph(&dir);
    assert!(circles(&graph).is_empty());
    assert_eq!(
        upward_imports(&graph),
        vec!["mesh/b -> weigh/low".to_string()]
    );

    let body = "    let x = '{';\n".repeat(98);
    let text = format!("pub fn long() {{\n{body}}}\nfn short() {{}}\nfn decl();\n");
    let lengths = function_lengths(&text);
    assert_eq!(
        lengths,
        vec![("long".to_string(), 1, 100), ("short".to_string(), 101, 1)]
    );
}
