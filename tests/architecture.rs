//! The crate's shape: no library module imports one that imports it back, so each can be
//! read, tested and replaced from the bottom up.
//!
//! The import graph is read from the source text, between top-level modules: every path
//! `crate::m…`, `crate::{m…, n…}` and `super::…` that climbs to the crate root counts,
//! in code outside `#[cfg(test)] mod` blocks, with `//` comments removed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The binary's own modules (next to main.rs), not the library's.
const BINARY_MODULES: [&str; 2] = ["cmd", "progress"];

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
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

fn identifier(s: &str) -> String {
    s.chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect()
}

/// The top-level modules a path right after `crate::` names: `m…` or `{m…, n…}`.
fn named_after_root(rest: &str, out: &mut BTreeSet<String>) {
    let rest = rest.trim_start();
    if let Some(group) = rest.strip_prefix('{') {
        let mut depth = 1usize;
        let mut item_start = true;
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                ',' if depth == 1 => item_start = true,
                c if depth == 1 && item_start && !c.is_whitespace() => {
                    item_start = false;
                    let name = identifier(&group[i..]);
                    if !name.is_empty() {
                        out.insert(name);
                    }
                }
                _ => {}
            }
        }
    } else {
        let name = identifier(rest);
        if !name.is_empty() {
            out.insert(name);
        }
    }
}

/// Top-level module → the top-level modules its library code imports.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap();
        let mut path: Vec<String> = rel
            .components()
            .map(|c| {
                c.as_os_str()
                    .to_string_lossy()
                    .trim_end_matches(".rs")
                    .to_string()
            })
            .collect();
        if path.last().is_some_and(|p| p == "mod") {
            path.pop();
        }
        let module = path[0].clone();
        if module == "main" || module == "lib" || BINARY_MODULES.contains(&module.as_str()) {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&file).unwrap());
        let mut named = BTreeSet::new();
        for (i, _) in code.match_indices("crate::") {
            named_after_root(&code[i + "crate::".len()..], &mut named);
        }
        // `super::` climbs one module per step; from depth d, d of them reach the root.
        let mut i = 0;
        while let Some(at) = code[i..].find("super::") {
            let start = i + at;
            let mut rest = &code[start..];
            let mut climbs = 0;
            while let Some(r) = rest.strip_prefix("super::") {
                climbs += 1;
                rest = r;
            }
            if climbs >= path.len() {
                named_after_root(rest, &mut named);
            }
            i = start + "super::".len() * climbs;
        }
        named.remove(&module);
        graph.entry(module).or_default().extend(named);
    }
    graph
}

/// Whether `to` can be reached from `from` along the graph's edges.
fn reaches(graph: &BTreeMap<String, BTreeSet<String>>, from: &str, to: &str) -> bool {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from.to_string()];
    while let Some(m) = stack.pop() {
        for d in graph.get(&m).into_iter().flatten() {
            if d == to {
                return true;
            }
            if seen.insert(d.clone()) {
                stack.push(d.clone());
            }
        }
    }
    false
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let graph = imports();
    assert!(graph.len() > 10, "read the crate: {graph:?}");
    let circular: Vec<&String> = graph.keys().filter(|m| reaches(&graph, m, m)).collect();
    assert!(
        circular.is_empty(),
        "modules in an import circle: {circular:?}"
    );
    // The leaves stay leaves: plain data and the rules it checks itself by.
    for (leaf, may) in [
        ("pose", &[][..]),
        ("names", &[][..]),
        ("spec", &["pose"][..]),
        ("robot", &["pose", "spec"][..]),
    ] {
        let deps = graph.get(leaf).cloned().unwrap_or_default();
        assert!(
            deps.iter().all(|d| may.contains(&d.as_str())),
            "{leaf} imports {deps:?}"
        );
    }
}

#[test]
fn the_reader_sees_every_spelling_of_an_import() {
    let mut named = BTreeSet::new();
    named_after_root("{world::World, sim::{Sample, Trace}, pose}", &mut named);
    assert_eq!(
        named,
        ["pose", "sim", "world"]
            .map(String::from)
            .into_iter()
            .collect()
    );
    let code = code_of(
        "use crate::a; // crate::b\n#[cfg(test)]\nmod tests { use crate::c; }\nuse crate::d;\n",
    );
    assert!(code.contains("crate::a") && code.contains("crate::d"));
    assert!(!code.contains("crate::b") && !code.contains("crate::c"));
}
