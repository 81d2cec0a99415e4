//! The crate's shape: no module imports one that imports it back, so each can be read,
//! tested and replaced from the bottom up. Held at every level: between the crate's
//! top-level modules, and between the files of each module directory (`record/`'s
//! `writer.rs`, `sink.rs`, …), where a subdirectory (`record/ros2/`) counts as one file
//! and has a graph of its own inside.
//!
//! The import graph is read from the source text. Every path that names a module of the
//! crate counts, however it is spelt: `crate::a::b`, `crate::{a::X, b::{c, d}}`,
//! `super::x`, `super::super::x`, `self::x`, and a bare `x::…` where `x` is a child
//! module; in code outside `#[cfg(test)] mod` blocks, with `//` comments removed. A path
//! counts as an import of the module that defines what it names, followed through `pub
//! use` re-exports: `super::RecordError`, re-exported by `record/mod.rs` from `error.rs`,
//! is an import of `error.rs`. A directory's `mod.rs` (and the crate's `lib.rs` or
//! `main.rs`) is its module's face, not a node of that module's graph: what it defines (a
//! trait, a registry) is what its files implement, so a file's import of it is not an
//! import of a sibling. An inline `mod x { … }` counts as part of its file.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

/// A module path from the crate root: `["record", "writer"]`; the root is `[]`.
type ModPath = Vec<String>;

/// One module: its file, its child modules, and what it re-exports (the name → the
/// absolute path of what it names).
#[derive(Debug, Default)]
struct Module {
    code: String,
    children: BTreeSet<String>,
    reexports: BTreeMap<String, ModPath>,
}

/// A crate's modules, from its root file down through the `mod` declarations.
struct Crate {
    name: String,
    modules: BTreeMap<ModPath, Module>,
}

/// `text` without `//` comments and without `#[cfg(test)] mod name { … }` blocks.
fn code_of(text: &str) -> String {
    let mut code = String::new();
    for line in text.lines() {
        code.push_str(line.split("//").next().unwrap());
        code.push('\n');
    }
    while let Some(at) = code.find("#[cfg(test)]") {
        let rest = &code[at..];
        let Some(open) = rest.find('{') else { break };
        let mut depth = 0usize;
        let mut end = rest.len();
        for (i, c) in rest[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + i + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        code.replace_range(at..at + end, "");
    }
    code
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The modules declared with `mod name;` (any visibility) in `code`.
fn declared_modules(code: &str) -> Vec<String> {
    code.lines()
        .filter_map(|line| {
            let mut words = line.split_whitespace().peekable();
            if words.peek().is_some_and(|w| w.starts_with("pub")) {
                words.next();
            }
            if words.next()? != "mod" {
                return None;
            }
            let name = words.next()?.strip_suffix(';')?;
            name.chars().all(is_ident).then(|| name.to_string())
        })
        .collect()
}

/// A path as written, groups expanded: its segments and the name it is imported as
/// (its `as` alias, or its last segment).
#[derive(Debug, PartialEq)]
struct Written {
    segments: Vec<String>,
    alias: Option<String>,
}

/// Reads the path that starts at byte `i` of `s` under `prefix` into `out`; returns the
/// byte after it.
fn read_path(s: &str, mut i: usize, prefix: &[String], out: &mut Vec<Written>) -> usize {
    let b = s.as_bytes();
    let skip_ws = |mut i: usize| {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        i
    };
    let mut segments = prefix.to_vec();
    loop {
        i = skip_ws(i);
        let start = i;
        while i < b.len() && is_ident(b[i] as char) {
            i += 1;
        }
        if i == start {
            // `a::*` or `a::<T>`: the path so far.
            out.push(Written {
                segments,
                alias: None,
            });
            return i;
        }
        segments.push(s[start..i].to_string());
        if !s[i..].starts_with("::") {
            let j = skip_ws(i);
            let alias = s[j..]
                .strip_prefix("as")
                .filter(|rest| rest.starts_with(char::is_whitespace))
                .map(|rest| {
                    rest.trim_start()
                        .chars()
                        .take_while(|&c| is_ident(c))
                        .collect()
                })
                .filter(|name: &String| !name.is_empty());
            out.push(Written { segments, alias });
            return i;
        }
        i = skip_ws(i + 2);
        if b.get(i) == Some(&b'{') {
            i += 1;
            loop {
                i = skip_ws(i);
                match b.get(i) {
                    None => return i,
                    Some(b'}') => return i + 1,
                    Some(b',') => i += 1,
                    Some(_) if s[i..].starts_with("self") && !is_ident_at(s, i + 4) => {
                        out.push(Written {
                            segments: segments.clone(),
                            alias: None,
                        });
                        i += 4;
                    }
                    Some(_) => {
                        let before = i;
                        i = read_path(s, i, &segments, out);
                        if i == before {
                            i += 1;
                        }
                    }
                }
            }
        }
    }
}

fn is_ident_at(s: &str, i: usize) -> bool {
    s[i..].chars().next().is_some_and(is_ident)
}

/// Every path in `code` with at least one `::`, as written, groups expanded.
fn paths(code: &str) -> Vec<Written> {
    let mut out = Vec::new();
    let mut i = 0;
    let mut previous = ' ';
    while i < code.len() {
        let c = code[i..].chars().next().unwrap();
        // A path starts at an identifier that does not continue one, a path (`::`), a
        // field or method (`.`), or a macro variable (`$crate`).
        if is_ident(c) && !is_ident(previous) && !matches!(previous, ':' | '.' | '$') {
            let mut end = i;
            while end < code.len() && is_ident_at(code, end) {
                end += 1;
            }
            if code[end..].starts_with("::") {
                let mut found = Vec::new();
                let after = read_path(code, i, &[], &mut found);
                out.extend(found.into_iter().filter(|w| w.segments.len() > 1));
                previous = ' ';
                i = after.max(end);
                continue;
            }
            previous = code[..end].chars().next_back().unwrap();
            i = end;
            continue;
        }
        previous = c;
        i += c.len_utf8();
    }
    out
}

/// `segments`, written in module `at`, as an absolute module path, if it starts inside
/// the crate (`crate`, `super`, `self`, or a child of `at`).
fn absolute(segments: &[String], at: &[String], children: &BTreeSet<String>) -> Option<ModPath> {
    let first = segments.first()?.as_str();
    match first {
        "crate" => Some(segments[1..].to_vec()),
        "self" => Some([at, &segments[1..]].concat()),
        "super" => {
            let climbs = segments.iter().take_while(|s| *s == "super").count();
            let base = at.len().checked_sub(climbs)?;
            Some([&at[..base], &segments[climbs..]].concat())
        }
        _ if children.contains(first) => Some([at, segments].concat()),
        _ => None,
    }
}

impl Crate {
    /// The crate whose root file is `root`, its files read with `read` (None: no file).
    fn load(name: &str, root: &Path, read: &dyn Fn(&Path) -> Option<String>) -> Crate {
        let mut modules = BTreeMap::new();
        let mut todo = vec![(ModPath::new(), root.to_path_buf())];
        while let Some((path, file)) = todo.pop() {
            let code = code_of(&read(&file).unwrap_or_else(|| panic!("{}", file.display())));
            // A root or mod.rs holds its children beside it; `a.rs`, in `a/`.
            let stem = file.file_stem().unwrap().to_string_lossy().to_string();
            let dir = if path.is_empty() || stem == "mod" {
                file.parent().unwrap().to_path_buf()
            } else {
                file.parent().unwrap().join(&stem)
            };
            let mut children = BTreeSet::new();
            for child in declared_modules(&code) {
                let flat = dir.join(format!("{child}.rs"));
                let nested = dir.join(&child).join("mod.rs");
                let child_file = if read(&flat).is_some() { flat } else { nested };
                todo.push(([path.clone(), vec![child.clone()]].concat(), child_file));
                children.insert(child);
            }
            modules.insert(
                path,
                Module {
                    code,
                    children,
                    reexports: BTreeMap::new(),
                },
            );
        }
        let mut krate = Crate {
            name: name.to_string(),
            modules,
        };
        krate.read_reexports();
        krate
    }

    /// Each module's `pub use` (any visibility but private) of a path inside the crate.
    fn read_reexports(&mut self) {
        let mut found = Vec::new();
        for (at, m) in &self.modules {
            let mut i = 0;
            while let Some(k) = m.code[i..].find("use ") {
                let start = i + k;
                i = start + 4;
                let before = m.code[..start].trim_end();
                let a_word = !m.code[..start].ends_with(is_ident);
                let public = before.ends_with("pub") || before.ends_with(')');
                if !a_word || !public {
                    continue;
                }
                let mut written = Vec::new();
                read_path(&m.code, i, &[], &mut written);
                for w in written {
                    let Some(target) = absolute(&w.segments, at, &m.children) else {
                        continue;
                    };
                    let name = w
                        .alias
                        .unwrap_or_else(|| w.segments.last().unwrap().clone());
                    found.push((at.clone(), name, target));
                }
            }
        }
        for (at, name, target) in found {
            self.modules
                .get_mut(&at)
                .unwrap()
                .reexports
                .insert(name, target);
        }
    }

    /// The module that defines what `path` names: the deepest module along it, followed
    /// through re-exports.
    fn resolve(&self, path: &[String], hops: usize) -> ModPath {
        let mut at = ModPath::new();
        for (k, segment) in path.iter().enumerate() {
            let m = &self.modules[&at];
            if m.children.contains(segment) {
                at.push(segment.clone());
            } else if let (Some(target), true) = (m.reexports.get(segment), hops < 16) {
                return self.resolve(&[&target[..], &path[k + 1..]].concat(), hops + 1);
            } else {
                break;
            }
        }
        at
    }

    /// Each module directory's graph (the crate root's is `[]`): its files → the files
    /// of the same directory they import.
    fn graphs(&self) -> BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> {
        let mut graphs: BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
        for (dir, m) in &self.modules {
            if !m.children.is_empty() {
                let graph = graphs.entry(dir.clone()).or_default();
                for child in &m.children {
                    graph.entry(child.clone()).or_default();
                }
            }
        }
        for (from, m) in &self.modules {
            for w in paths(&m.code) {
                let Some(path) = absolute(&w.segments, from, &m.children) else {
                    continue;
                };
                let to = self.resolve(&path, 0);
                // The edge is in the graph of the directory both are in, between the two
                // files (or subdirectories) of it that hold them; none if one is its face.
                let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
                if common < from.len() && common < to.len() {
                    graphs
                        .entry(from[..common].to_vec())
                        .or_default()
                        .entry(from[common].clone())
                        .or_default()
                        .insert(to[common].clone());
                }
            }
        }
        graphs
    }

    /// Where a directory is: `tracksim (lib)` for the root, `record/` for one below it.
    fn place(&self, dir: &[String]) -> String {
        if dir.is_empty() {
            self.name.clone()
        } else {
            format!("{} {}/", self.name, dir.join("/"))
        }
    }
}

/// Whether `to` can be reached from `from` along the graph's edges.
fn reaches(graph: &BTreeMap<String, BTreeSet<String>>, from: &str, to: &str) -> bool {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from];
    while let Some(m) = stack.pop() {
        for d in graph.get(m).into_iter().flatten() {
            if d == to {
                return true;
            }
            if seen.insert(d.as_str()) {
                stack.push(d);
            }
        }
    }
    false
}

/// The shortest circle through `node`, if there is one: `[node, …, node]`.
fn circle_through(graph: &BTreeMap<String, BTreeSet<String>>, node: &str) -> Option<Vec<String>> {
    let mut parent: BTreeMap<&str, &str> = BTreeMap::new();
    let mut queue = VecDeque::from([node]);
    while let Some(m) = queue.pop_front() {
        for d in graph.get(m).into_iter().flatten() {
            if d == node {
                let mut chain = Vec::new();
                let mut at = m;
                while at != node {
                    chain.push(at.to_string());
                    at = parent[at];
                }
                chain.reverse();
                return Some([vec![node.to_string()], chain, vec![node.to_string()]].concat());
            }
            if !parent.contains_key(d.as_str()) {
                parent.insert(d, m);
                queue.push_back(d);
            }
        }
    }
    None
}

/// Every knot of `graph` (files that import each other round, directly or not), once:
/// the shortest circle through its first file, and all its files.
fn circles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<(Vec<String>, Vec<String>)> {
    let mut reported: BTreeSet<String> = BTreeSet::new();
    let mut out = Vec::new();
    for node in graph.keys() {
        if reported.contains(node) {
            continue;
        }
        if let Some(circle) = circle_through(graph, node) {
            let knot: Vec<String> = graph
                .keys()
                .filter(|n| reaches(graph, node, n) && reaches(graph, n, node))
                .cloned()
                .collect();
            reported.extend(knot.iter().cloned());
            out.push((circle, knot));
        }
    }
    out
}

fn read_file(path: &Path) -> Option<String> {
    std::fs::read_to_string(path).ok()
}

/// The library and the binary.
fn crates() -> [Crate; 2] {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    [
        Crate::load("tracksim (lib)", &src.join("lib.rs"), &read_file),
        Crate::load("tracksim (bin)", &src.join("main.rs"), &read_file),
    ]
}

#[test]
fn no_module_or_file_imports_one_that_imports_it_back() {
    let [lib, bin] = crates();
    assert!(
        lib.modules.len() > 40,
        "read the crate: {:?}",
        lib.modules.keys()
    );
    let mut found = Vec::new();
    for krate in [&lib, &bin] {
        for (dir, graph) in krate.graphs() {
            let circles = circles(&graph);
            eprintln!(
                "{}: {} {}, {} circles",
                krate.place(&dir),
                graph.len(),
                if dir.is_empty() { "modules" } else { "files" },
                circles.len()
            );
            for (circle, knot) in circles {
                found.push(format!(
                    "{}: {} (the knot: {})",
                    krate.place(&dir),
                    circle.join(" → "),
                    knot.join(", ")
                ));
            }
        }
    }
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
    // The graphs were read: the schedule imports the writer thread, the run the recorder.
    let graphs = lib.graphs();
    assert!(graphs[&vec!["record".to_string()]]["writer"].contains("pipe"));
    let top = &graphs[&ModPath::new()];
    assert!(top["run"].contains("record"));
    // The leaves stay leaves: plain data and the rules it checks itself by.
    for (leaf, may) in [
        ("pose", &[][..]),
        ("names", &[][..]),
        ("spec", &["pose"][..]),
        ("robot", &["pose", "spec"][..]),
    ] {
        let deps = top.get(leaf).cloned().unwrap_or_default();
        assert!(
            deps.iter().all(|d| may.contains(&d.as_str())),
            "{leaf} imports {deps:?}"
        );
    }
}

/// `files`, as a crate whose root is `lib.rs`.
fn fake(files: &[(&str, &str)]) -> Crate {
    let files: BTreeMap<PathBuf, String> = files
        .iter()
        .map(|(p, t)| (PathBuf::from(p), t.to_string()))
        .collect();
    Crate::load("fake", Path::new("lib.rs"), &|p: &Path| {
        files.get(p).cloned()
    })
}

#[test]
fn the_reader_sees_every_spelling_of_an_import() {
    let segments = |code: &str| -> Vec<String> {
        paths(code)
            .into_iter()
            .map(|w| w.segments.join("::"))
            .collect()
    };
    assert_eq!(
        segments("use crate::{world::World, sim::{self, Sample}, pose};"),
        [
            "crate::world::World",
            "crate::sim",
            "crate::sim::Sample",
            "crate::pose"
        ]
    );
    assert_eq!(
        segments("let x = super::super::a::f(self::b::C, x.y::<T>(), $crate::z::W);"),
        ["super::super::a::f", "self::b::C"]
    );
    assert_eq!(
        paths("pub use a::B as C;")[0],
        Written {
            segments: vec!["a".into(), "B".into()],
            alias: Some("C".into()),
        }
    );
    let code = code_of(
        "use crate::a; // crate::b\n#[cfg(test)]\nmod tests { use crate::c; }\nuse crate::d;\n",
    );
    assert!(code.contains("crate::a") && code.contains("crate::d"));
    assert!(!code.contains("crate::b") && !code.contains("crate::c"));
}

#[test]
fn a_circle_through_a_re_export_or_a_subdirectory_is_found() {
    let krate = fake(&[
        ("lib.rs", "pub mod m;\npub mod top;\n"),
        ("top.rs", "use crate::m::Thing;\n"),
        (
            "m/mod.rs",
            "pub mod a;\npub mod b;\npub mod d;\npub use b::Error;\npub trait Face {}\n",
        ),
        // a → b through the face's re-export; its use of the face's own trait is none.
        ("m/a.rs", "use super::{Error, Face};\n"),
        ("m/b.rs", "fn f() { crate::m::d::g(); }\n"),
        ("m/d/mod.rs", "pub mod x;\npub fn g() { x::h(); }\n"),
        // A file of the subdirectory d: d → a.
        ("m/d/x.rs", "pub fn h() { super::super::a::k(); }\n"),
    ]);
    let graphs = krate.graphs();
    let m = &graphs[&vec!["m".to_string()]];
    let found = circles(m);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].0, ["a", "b", "d", "a"]);
    assert_eq!(found[0].1, ["a", "b", "d"]);
    // Inside d, the face's call of its child is not an edge; top's import is at the root.
    assert!(circles(&graphs[&vec!["m".to_string(), "d".to_string()]]).is_empty());
    assert_eq!(
        graphs[&ModPath::new()]["top"],
        BTreeSet::from(["m".to_string()])
    );
}
