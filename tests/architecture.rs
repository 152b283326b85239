//! The shape of the code, checked so that it cannot drift: the modules' imports run one way (no
//! circle, and every one down the floors that `src/lib.rs` draws), no file of `src/` is over 600
//! lines, a take's steps are short, the CLI does no library work, and the README stays short,
//! its layout the tree's and its links alive.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 600;
const MAX_TAKE_FN_LINES: usize = 60;
const MAX_README_LINES: usize = 250;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(rust_files(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// A file's module path under `src/` (`["take", "load"]`; `mod.rs` is its folder's module).
fn module_of(file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(root().join("src")).unwrap().with_extension("");
    let mut m: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if m.last().is_some_and(|s| s == "mod") {
        m.pop();
    }
    m
}

/// The library's files with their module paths, test-only files (declared `#[cfg(test)] mod x;`)
/// left out; the binary's (`main.rs`, `cli/`) too.
fn library_modules() -> BTreeMap<Vec<String>, String> {
    let files = rust_files(&root().join("src"));
    let mut tests_only = BTreeSet::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for w in lines.windows(2) {
            if w[0].trim() == "#[cfg(test)]" {
                if let Some(name) = w[1].trim().strip_prefix("mod ").and_then(|s| s.strip_suffix(';')) {
                    let mut m = module_of(f);
                    if !f.ends_with("mod.rs") && !f.ends_with("lib.rs") {
                        m.pop();
                    }
                    if f.ends_with("lib.rs") {
                        m.clear();
                    }
                    m.push(name.to_string());
                    tests_only.insert(m);
                }
            }
        }
    }
    let mut out = BTreeMap::new();
    for f in files {
        let m = module_of(&f);
        if m == ["lib"] || m == ["main"] || m.first().is_some_and(|s| s == "cli") || tests_only.contains(&m) {
            continue;
        }
        out.insert(m, code_of(&std::fs::read_to_string(&f).unwrap()));
    }
    out
}

/// A file's code as the build sees it outside tests: its `#[cfg(test)] mod tests { .. }` (at the
/// end of a file) and its comments left out.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod ") {
        Some(k) if text[k..].lines().nth(1).is_some_and(|l| l.trim_end().ends_with('{')) => &text[..k],
        _ => text,
    };
    text.lines().map(|l| l.find("//").map_or(l, |k| &l[..k])).collect::<Vec<_>>().join("\n")
}

/// The paths a module's code names: `crate::a::b`, `super::a`, and the items of `use crate::{..}`
/// groups, each as a path from the crate's root.
fn paths_named(module: &[String], code: &str) -> Vec<Vec<String>> {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = Vec::new();
    let bytes: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < bytes.len() {
        let at_word = i == 0 || !ident(bytes[i - 1]);
        let rest: String = bytes[i..bytes.len().min(i + 7)].iter().collect();
        let base: Option<(Vec<String>, usize)> = if at_word && rest.starts_with("crate::") {
            Some((Vec::new(), 7))
        } else if at_word && rest.starts_with("super::") {
            let mut b = module.to_vec();
            b.pop();
            Some((b, 7))
        } else {
            None
        };
        let Some((mut path, skip)) = base else {
            i += 1;
            continue;
        };
        i += skip;
        // super::super::...
        while bytes[i..bytes.len().min(i + 7)].iter().collect::<String>() == "super::" {
            path.pop();
            i += 7;
        }
        if bytes.get(i) == Some(&'{') {
            // A group: each item's first segments, to the depth of the group.
            let mut depth = 0;
            let mut item = String::new();
            while i < bytes.len() {
                let c = bytes[i];
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    _ => {}
                }
                if depth == 1 && (c == ',' || c == '}' || c == '{') || depth == 0 {
                    let segs: Vec<String> = item.split("::").map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
                    if !segs.is_empty() {
                        out.push(path.iter().cloned().chain(segs).collect());
                    }
                    item.clear();
                    if depth == 0 {
                        break;
                    }
                } else if depth == 1 {
                    item.push(c);
                }
                i += 1;
            }
            continue;
        }
        let mut segs = path;
        let mut seg = String::new();
        while i < bytes.len() && (ident(bytes[i]) || bytes[i] == ':') {
            if bytes[i] == ':' {
                if !seg.is_empty() {
                    segs.push(std::mem::take(&mut seg));
                }
            } else {
                seg.push(bytes[i]);
            }
            i += 1;
        }
        if !seg.is_empty() {
            segs.push(seg);
        }
        out.push(segs);
    }
    out
}

/// The module a path lands in: its longest prefix that is a module of `modules`.
fn resolve<'a>(path: &[String], modules: &'a BTreeMap<Vec<String>, String>) -> Option<&'a Vec<String>> {
    (1..=path.len()).rev().find_map(|k| modules.get_key_value(&path[..k]).map(|(m, _)| m))
}

/// Imports between top-level modules, and between modules (paths from the crate's root).
type Edges = (BTreeSet<(String, String)>, BTreeSet<(Vec<String>, Vec<String>)>);

/// Edges between modules of the library at two grains: between top-level modules, and between
/// modules none of which holds the other (a parent and its children are one room).
fn edges(modules: &BTreeMap<Vec<String>, String>) -> Edges {
    let (mut top, mut files) = (BTreeSet::new(), BTreeSet::new());
    for (m, code) in modules {
        for p in paths_named(m, code) {
            let Some(t) = resolve(&p, modules) else { continue };
            if t[0] != m[0] {
                top.insert((m[0].clone(), t[0].clone()));
            }
            if !t.starts_with(m) && !m.starts_with(t) {
                files.insert((m.clone(), t.clone()));
            }
        }
    }
    (top, files)
}

/// A circle in the graph `edges`, if there is one.
fn circle<N: Ord + Clone>(edges: &BTreeSet<(N, N)>) -> Option<Vec<N>> {
    let nodes: Vec<&N> = edges.iter().flat_map(|(a, b)| [a, b]).collect::<BTreeSet<_>>().into_iter().collect();
    let at = |n: &N| nodes.binary_search(&n).unwrap();
    let mut next = vec![Vec::new(); nodes.len()];
    for (a, b) in edges {
        next[at(a)].push(at(b));
    }
    // Depth-first, with the path kept: a node met again on the path closes a circle.
    fn visit(n: usize, next: &[Vec<usize>], path: &mut Vec<usize>, done: &mut [bool]) -> Option<Vec<usize>> {
        if let Some(k) = path.iter().position(|&p| p == n) {
            return Some(path[k..].to_vec());
        }
        if done[n] {
            return None;
        }
        path.push(n);
        for &m in &next[n] {
            if let Some(c) = visit(m, next, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done[n] = true;
        None
    }
    let mut done = vec![false; nodes.len()];
    (0..nodes.len()).find_map(|n| visit(n, &next, &mut Vec::new(), &mut done)).map(|c| c.into_iter().map(|k| nodes[k].clone()).collect())
}

#[test]
fn the_reader_of_paths_finds_groups_and_supers() {
    let m = vec!["take".to_string(), "load".to_string()];
    let p = paths_named(&m, "use crate::{body::BodyDims, capture::{Capture, LoadOptions}, Result};\nlet x = super::check::view_check(y);");
    let s: Vec<String> = p.iter().map(|p| p.join("::")).collect();
    assert_eq!(s, ["body::BodyDims", "capture", "Result", "take::check::view_check"], "{s:?}");
}

#[test]
fn the_search_for_circles_finds_one_and_none() {
    let with: BTreeSet<(u8, u8)> = [(1, 2), (2, 3), (3, 1), (3, 4)].into();
    assert_eq!(circle(&with).map(|c| c.len()), Some(3));
    let without: BTreeSet<(u8, u8)> = [(1, 2), (2, 3), (1, 3)].into();
    assert_eq!(circle(&without), None);
}

#[test]
fn no_import_circle_between_modules() {
    let modules = library_modules();
    let (top, files) = edges(&modules);
    assert!(!top.is_empty() && !files.is_empty(), "the imports were read");
    assert_eq!(circle(&top), None, "a circle of top-level modules");
    assert_eq!(circle(&files), None, "a circle of modules");
}

/// The floors `src/lib.rs`'s module doc draws: the rows `| N | `a`, `b` | ... |` of its table.
fn floors() -> BTreeMap<String, u32> {
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).unwrap();
    let mut out = BTreeMap::new();
    for line in lib.lines().filter_map(|l| l.strip_prefix("//!")) {
        let cells: Vec<&str> = line.trim().split('|').map(str::trim).collect();
        let Some(n) = cells.get(1).and_then(|w| w.parse::<u32>().ok()) else { continue };
        for w in cells[2].split(',').map(|w| w.trim().trim_matches('`')).filter(|w| !w.is_empty()) {
            assert!(out.insert(w.to_string(), n).is_none(), "{w} on two floors");
        }
    }
    out
}

#[test]
fn every_import_runs_down_the_floors_that_lib_rs_draws() {
    let modules = library_modules();
    let floor = floors();
    let tops: BTreeSet<&String> = modules.keys().map(|m| &m[0]).collect();
    let drawn: BTreeSet<&String> = floor.keys().collect();
    assert_eq!(tops, drawn, "lib.rs's floors name every module once");
    for (a, b) in edges(&modules).0 {
        assert!(floor[&b] < floor[&a], "{a} (floor {}) uses {b} (floor {}): draw {b} lower, or move the code", floor[&a], floor[&b]);
    }
}

#[test]
fn no_file_of_src_is_over_600_lines() {
    for f in rust_files(&root().join("src")) {
        let n = std::fs::read_to_string(&f).unwrap().lines().count();
        assert!(n <= MAX_FILE_LINES, "{}: {n} lines", f.display());
    }
}

#[test]
fn a_takes_steps_are_short() {
    let mut measured = 0;
    for f in rust_files(&root().join("src/take")) {
        let text = std::fs::read_to_string(&f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let mut open: Option<(usize, &str)> = None;
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim_start();
            let indent = l.len() - t.len();
            let is_fn =
                t.starts_with("fn ") || t.starts_with("pub fn ") || t.starts_with("pub(super) fn ") || t.starts_with("pub(crate) fn ");
            if is_fn && indent <= 4 && open.is_none() {
                // A function on one line (`fn message(&mut self, _line: &str) {}`) is short.
                if l.trim_end().ends_with('}') {
                    measured += 1;
                    continue;
                }
                open = Some((i, l));
            }
            if let Some((start, head)) = open {
                let closes = l.trim() == "}" && indent == head.len() - head.trim_start().len();
                if closes {
                    let n = i - start + 1;
                    assert!(n <= MAX_TAKE_FN_LINES, "{}:{}: {n} lines: {}", f.display(), start + 1, head.trim());
                    measured += 1;
                    open = None;
                }
            }
        }
    }
    // The take's steps were found and measured (track_take, prepare, load, track, check, write, ...).
    assert!(measured >= 20, "only {measured} functions of src/take measured");
}

#[test]
fn the_command_line_only_parses_and_prints() {
    // Files, folders and runs are the library's: a command that writes one itself has library
    // work in it.
    for f in rust_files(&root().join("src/cli")) {
        let code = code_of(&std::fs::read_to_string(&f).unwrap());
        for word in ["std::fs::", "write_atomic", "create_dir", "File::create", "Tracker {"] {
            assert!(!code.contains(word), "{}: `{word}`: library work in the CLI", f.display());
        }
    }
}

/// The README's `## Layout` section: the names its bullets give (`` - `name` ``).
fn readme_layout(readme: &str) -> BTreeSet<String> {
    let section = readme.split("\n## Layout").nth(1).expect("README has a Layout section");
    let section = section.split("\n## ").next().unwrap();
    section
        .lines()
        .filter_map(|l| l.strip_prefix("- `"))
        .filter_map(|l| l.split('`').next())
        .map(|n| n.trim_end_matches('/').trim_end_matches(".rs").to_string())
        .collect()
}

#[test]
fn the_readme_is_short_its_layout_the_trees_and_its_links_alive() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let n = readme.lines().count();
    assert!(n <= MAX_README_LINES, "README.md: {n} lines");
    let mut tree: BTreeSet<String> = BTreeSet::new();
    for e in std::fs::read_dir(root().join("src")).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if p.is_dir() || p.extension().is_some_and(|x| x == "rs") {
            tree.insert(name);
        }
    }
    assert_eq!(readme_layout(&readme), tree, "README's Layout lists every module of src/, and only those");
    for doc in ["README.md", "BENCHMARKS.md"] {
        let text = std::fs::read_to_string(root().join(doc)).unwrap();
        for link in text.split("](").skip(1).filter_map(|s| s.split(')').next()) {
            let target = link.split('#').next().unwrap();
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            assert!(root().join(target).exists(), "{doc}: a dead link to {target}");
        }
    }
}
