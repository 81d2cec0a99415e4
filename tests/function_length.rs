//! No function in the crate is longer than `MAX_LINES`: a function that long holds several
//! ideas, and each should have a name and a doc comment of its own.
//!
//! A function's length is counted from the line of its `fn` keyword to the line of its
//! closing brace (attributes and doc comments above it not counted), for every function
//! under src/: free functions, methods, trait methods with a default body, nested
//! functions (which count in their parent's length too). The source is read as text:
//! comments, string literals (raw ones too) and character literals are blanked first, so
//! that a brace inside them is not taken for one of the code's.

use std::path::{Path, PathBuf};

/// The longest a function may be, in lines.
const MAX_LINES: usize = 120;

/// One function found: its name, the line of its `fn` (1-based) and its length in lines.
#[derive(Debug, Clone, PartialEq)]
struct Function {
    name: String,
    line: usize,
    lines: usize,
}

fn ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// `source` with every comment, string literal and character literal replaced by spaces
/// (newlines kept, so that line numbers stay), leaving only the code's own braces.
fn blank_literals(source: &str) -> String {
    let s: Vec<char> = source.chars().collect();
    let mut out = String::with_capacity(source.len());
    let mut i = 0;
    while i < s.len() {
        match literal_end(&s, i) {
            Some(end) => {
                let end = end.min(s.len());
                out.extend(s[i..end].iter().map(|&c| if c == '\n' { c } else { ' ' }));
                i = end;
            }
            None => {
                out.push(s[i]);
                i += 1;
            }
        }
    }
    out
}

/// Where the comment or literal that starts at `i` ends (one past it), if one does.
fn literal_end(s: &[char], i: usize) -> Option<usize> {
    match (s[i], s.get(i + 1)) {
        ('/', Some('/')) => Some(
            s[i..]
                .iter()
                .position(|&c| c == '\n')
                .map_or(s.len(), |k| i + k),
        ),
        ('/', Some('*')) => Some(block_comment_end(s, i)),
        ('"', _) => Some(string_end(s, i)),
        ('\'', _) => char_literal_end(s, i),
        _ if i == 0 || !ident(s[i - 1]) => raw_string_end(s, i),
        _ => None,
    }
}

/// The end of the block comment at `i`: block comments nest in Rust.
fn block_comment_end(s: &[char], i: usize) -> usize {
    let (mut depth, mut j) = (0usize, i);
    while j < s.len() {
        if s[j] == '/' && s.get(j + 1) == Some(&'*') {
            depth += 1;
            j += 2;
        } else if s[j] == '*' && s.get(j + 1) == Some(&'/') {
            depth -= 1;
            j += 2;
            if depth == 0 {
                break;
            }
        } else {
            j += 1;
        }
    }
    j
}

/// The end of the string literal whose opening quote is at `i` (`b"…"` and `c"…"` too:
/// their prefix is left as an identifier).
fn string_end(s: &[char], i: usize) -> usize {
    let mut j = i + 1;
    while j < s.len() && s[j] != '"' {
        j += if s[j] == '\\' { 2 } else { 1 };
    }
    j + 1
}

/// The end of the character literal at `i` ('x', '\n', '\'', '\u{7b}', '{'), or none
/// for a lifetime or a label ('a), which is code.
fn char_literal_end(s: &[char], i: usize) -> Option<usize> {
    if s.get(i + 1) == Some(&'\\') {
        // Past the escaped character itself, which may be a quote.
        let mut j = i + 3;
        while j < s.len() && s[j] != '\'' {
            j += 1;
        }
        Some(j + 1)
    } else if s.get(i + 2) == Some(&'\'') {
        Some(i + 3)
    } else {
        None
    }
}

/// Where the raw string literal starting at `i` ends (one past its last `#`), if one
/// does: `r"…"`, `r#"…"#`, `br##"…"##`, `cr"…"`.
fn raw_string_end(s: &[char], i: usize) -> Option<usize> {
    let mut j = i;
    if matches!(s.get(j), Some('b' | 'c')) {
        j += 1;
    }
    if s.get(j) != Some(&'r') {
        return None;
    }
    j += 1;
    let hashes = s[j..].iter().take_while(|&&c| c == '#').count();
    j += hashes;
    if s.get(j) != Some(&'"') {
        return None; // r#ident, a raw identifier, or a plain identifier
    }
    j += 1;
    while j < s.len() {
        if s[j] == '"'
            && s[j + 1..]
                .iter()
                .take(hashes)
                .filter(|&&c| c == '#')
                .count()
                == hashes
        {
            return Some(j + 1 + hashes);
        }
        j += 1;
    }
    Some(s.len())
}

/// Every function with a body in `source`, in the order of their `fn`.
fn functions(source: &str) -> Vec<Function> {
    let code: Vec<char> = blank_literals(source).chars().collect();
    let line_of = |at: usize| 1 + code[..at].iter().filter(|&&c| c == '\n').count();
    let mut found = Vec::new();
    for at in 0..code.len().saturating_sub(2) {
        let keyword = code[at] == 'f'
            && code[at + 1] == 'n'
            && code[at + 2].is_whitespace()
            && (at == 0 || !(ident(code[at - 1]) || code[at - 1] == '#'));
        if !keyword {
            continue;
        }
        // The name: `fn name`, or `fn r#name`; `fn(` is a function pointer type.
        let mut j = at + 2;
        while j < code.len() && code[j].is_whitespace() {
            j += 1;
        }
        if code[j..].starts_with(&['r', '#']) {
            j += 2;
        }
        let name: String = code[j..].iter().take_while(|&&c| ident(c)).collect();
        if name.is_empty() {
            continue;
        }
        let Some(open) = body_start(&code, j + name.len()) else {
            continue; // a declaration without a body: a trait's required method
        };
        let Some(close) = matching_brace(&code, open) else {
            continue;
        };
        let line = line_of(at);
        found.push(Function {
            name,
            line,
            lines: line_of(close) - line + 1,
        });
    }
    found
}

/// The `{` that opens the body of the function whose signature starts at `from`: the
/// first one outside the signature's parentheses, brackets and generics (a const generic
/// argument may hold braces: `Foo<{ N + 1 }>`), or `None` at a `;` first.
fn body_start(code: &[char], from: usize) -> Option<usize> {
    let mut depth = 0i64;
    let mut k = from;
    while k < code.len() {
        match code[k] {
            '(' | '[' | '<' => depth += 1,
            ')' | ']' => depth -= 1,
            // `->` is an arrow, not a closing angle bracket.
            '>' if code[k - 1] == '-' => {}
            '>' => depth -= 1,
            '{' if depth <= 0 => return Some(k),
            // Braces inside the signature: a const generic argument, a struct pattern.
            '{' => k = matching_brace(code, k)?,
            ';' if depth <= 0 => return None,
            _ => {}
        }
        k += 1;
    }
    None
}

/// The `}` that closes the `{` at `open`.
fn matching_brace(code: &[char], open: usize) -> Option<usize> {
    let mut depth = 0usize;
    for (k, &c) in code.iter().enumerate().skip(open) {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return Some(k);
                }
            }
            _ => {}
        }
    }
    None
}

/// Every `.rs` file under `dir`, in name order.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_function_is_longer_than_the_limit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    sources(&root.join("src"), &mut files);
    let mut too_long = Vec::new();
    for file in files {
        let rel = file
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        for f in functions(&std::fs::read_to_string(&file).unwrap()) {
            if f.lines <= MAX_LINES {
                continue;
            }
            too_long.push(format!(
                "{rel}:{} fn {} is {} lines",
                f.line, f.name, f.lines
            ));
        }
    }
    assert!(
        too_long.is_empty(),
        "functions over {MAX_LINES} lines (split each where it holds several ideas):\n{}",
        too_long.join("\n")
    );
}

/// The counter on input written to fool it: braces in strings, raw strings, characters
/// and comments; lifetimes beside character literals; generics, where-clauses,
/// attributes, visibility and qualifiers; nested functions; declarations without a body
/// and function pointer types, which are not functions; braces in a parameter's pattern.
/// (The source's first line is empty: `first` is on line 8.)
#[test]
fn the_counter_is_not_fooled_by_braces_that_are_not_code() {
    let source = r####"
//! A module doc with a brace { and fn fake() {
use std::fmt;

/* a block comment { with /* a nested one } */ and fn inside() { } */
#[inline]
#[allow(dead_code)]
pub(crate) const fn first<'a, T: Clone, const N: usize>(x: &'a [T; N]) -> &'a T
where
    T: fmt::Debug,
{
    let open = "{ \" {";
    let raw = r#"}" } "#;
    let raw2 = br##"{ "# }"##;
    let c = '{';
    let q = '\'';
    let u = '\u{7d}';
    let b = (b'}', b"} {", '"', "\\");
    let label: &'a T = 'outer: loop { break 'outer &x[0]; };
    // a comment } with a brace
    label
}

trait Shape {
    fn area(&self) -> f64;
    fn name(&self) -> String {
        format!("{}", "}")
    }
}

pub fn takes_pointer(f: fn(u8) -> u8, g: impl Fn(u8) -> Box<dyn Fn(u8) -> u8>) -> u8 {
    fn nested(
        a: u8,
    ) -> u8 {
        a
    }
    nested(f(1)) + g(2)(3)
}

impl<T> Wrapper<{ 1 + 1 }, T> {
    pub async unsafe fn r#type(self) {}
}

extern "C" fn callback() {
}

fn pattern(Point { x, y }: Point) -> bool {
    let s = "fn fake() { {";
    x == y
}
"####;
    let got: Vec<(String, usize, usize)> = functions(source)
        .into_iter()
        .map(|f| (f.name, f.line, f.lines))
        .collect();
    let expected = [
        ("first", 8, 15),
        ("name", 26, 3),
        ("takes_pointer", 31, 8),
        ("nested", 32, 5),
        ("type", 41, 1),
        ("callback", 44, 2),
        ("pattern", 47, 4),
    ];
    let expected: Vec<(String, usize, usize)> = expected
        .iter()
        .map(|(n, l, k)| (n.to_string(), *l, *k))
        .collect();
    assert_eq!(got, expected);
}

#[test]
fn blanking_keeps_lines_and_removes_only_literals_and_comments() {
    let source = "let s = \"a\nb\"; // c\nlet d = '\"'; x /* y */ z\nr#\"q\n\"# 'a";
    let blanked = blank_literals(source);
    assert_eq!(blanked.lines().count(), source.lines().count());
    assert_eq!(blanked.len(), source.len());
    assert!(!blanked.contains(['"', 'c', 'y', 'q']), "{blanked:?}");
    assert!(blanked.contains("x") && blanked.contains("z") && blanked.ends_with("'a"));
}
