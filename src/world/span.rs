//! From byte offsets to line:column and dotted field paths, and back.
//!
//! serde errors from the `toml` crate carry a byte span but no public key path, and the
//! validation of a deserialised world knows the path but no span. Both are answered
//! here from one spanned parse of the same text (`toml::de::DeTable`).

use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The key written on the line of byte `offset`, under the last `[table]` header above
/// it: the best name for a field in text that does not parse as TOML.
pub fn key_on_line(text: &str, offset: usize) -> Option<String> {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let key = line.split_once('=')?.0.trim();
    let bare = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
    };
    if !bare(key) {
        return None;
    }
    let header = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && l.ends_with(']'))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim());
    Some(match header {
        Some(table) if bare(table) => format!("{table}.{key}"),
        _ => key.to_string(),
    })
}

/// The spanned parse of a world file's text; `None` if the text is not valid TOML.
///
/// Parsed when a refusal first asks for a position: a world that is read without one
/// is parsed once.
pub struct SpanIndex<'a> {
    text: &'a str,
    root: std::cell::OnceCell<Option<Spanned<DeTable<'a>>>>,
}

impl<'a> SpanIndex<'a> {
    pub fn new(text: &'a str) -> Self {
        Self {
            text,
            root: std::cell::OnceCell::new(),
        }
    }

    fn root(&self) -> Option<&Spanned<DeTable<'a>>> {
        self.root
            .get_or_init(|| DeTable::parse(self.text).ok())
            .as_ref()
    }

    /// Byte offset of the value at a dotted `path` (`reference.circle.radius`), or of the
    /// deepest table on the path that exists.
    ///
    /// A segment may index an array: `walls[2].thickness`.
    pub fn offset_of(&self, path: &str) -> Option<usize> {
        self.lookup(path).map(|(offset, _)| offset)
    }

    /// Whether the text writes a value at the dotted `path` itself (not only a table on
    /// the way to it).
    pub fn writes(&self, path: &str) -> bool {
        self.lookup(path).is_some_and(|(_, whole)| whole)
    }

    /// The offset [`SpanIndex::offset_of`] gives, and whether it is of the whole path.
    fn lookup(&self, path: &str) -> Option<(usize, bool)> {
        let root = self.root()?;
        let mut table = root.get_ref();
        let mut found = None;
        let segments = path.split('.').count();
        for (depth, segment) in path.split('.').enumerate() {
            let (key, index) = match segment.split_once('[') {
                Some((key, rest)) => (key, rest.trim_end_matches(']').parse::<usize>().ok()),
                None => (segment, None),
            };
            let Some((_, mut value)) = table.get_key_value(key) else {
                break;
            };
            if let Some(i) = index {
                match value.get_ref().get(i) {
                    Some(item) => value = item,
                    None => break,
                }
            }
            found = Some((value.span().start, depth + 1 == segments));
            match value.get_ref() {
                DeValue::Table(t) => table = t,
                _ => break,
            }
        }
        found
    }

    /// The dotted path of the deepest key whose key or value covers byte `offset`.
    ///
    /// Every table is searched, not only those whose span covers the offset: a
    /// `[table]` header's span does not cover the keys written under it.
    pub fn path_at(&self, offset: usize) -> Option<String> {
        fn search(table: &DeTable<'_>, offset: usize, path: &mut Vec<String>) -> bool {
            let covers = |r: std::ops::Range<usize>| r.start <= offset && offset < r.end;
            for (key, value) in table.iter() {
                path.push(key.get_ref().to_string());
                match value.get_ref() {
                    DeValue::Table(inner) if search(inner, offset, path) => return true,
                    DeValue::Array(items) => {
                        for (i, item) in items.iter().enumerate() {
                            if let DeValue::Table(inner) = item.get_ref() {
                                let name = path.pop().unwrap_or_default();
                                path.push(format!("{name}[{i}]"));
                                if search(inner, offset, path) {
                                    return true;
                                }
                                path.pop();
                                path.push(name);
                            }
                        }
                    }
                    _ => {}
                }
                if covers(key.span()) || covers(value.span()) {
                    return true;
                }
                path.pop();
            }
            false
        }
        let mut path = Vec::new();
        search(self.root()?.get_ref(), offset, &mut path).then(|| path.join("."))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "duration = 1.0\n\n[tracker]\nkx = 0.5\nto = 0.1\n";

    #[test]
    fn line_col_counts_from_one() {
        assert_eq!(line_col(TEXT, 0), (1, 1));
        let kx = TEXT.find("kx").unwrap();
        assert_eq!(line_col(TEXT, kx), (4, 1));
        assert_eq!(line_col(TEXT, kx + 5), (4, 6));
    }

    #[test]
    fn key_on_line_names_broken_lines() {
        let text = "duration = 1\n[tracker]\nkx = 0..5\n";
        let off = text.find("0..5").unwrap();
        assert_eq!(key_on_line(text, off).as_deref(), Some("tracker.kx"));
        assert_eq!(key_on_line("a = [1,\n", 7).as_deref(), Some("a"));
        assert_eq!(key_on_line("[[x]]\n", 2), None);
    }

    #[test]
    fn paths_and_offsets_round_trip() {
        let index = SpanIndex::new(TEXT);
        let off = index.offset_of("tracker.to").unwrap();
        assert_eq!(line_col(TEXT, off), (5, 6));
        assert_eq!(index.path_at(off).as_deref(), Some("tracker.to"));
        assert_eq!(
            index.path_at(TEXT.find("kx").unwrap()).as_deref(),
            Some("tracker.kx")
        );
    }
}
