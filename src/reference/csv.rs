//! A timed reference from a CSV file: rows `t, x, y` (s, m, m), read with the `csv`
//! crate (RFC 4180: quoted fields, CRLF line ends). A first row that is not numbers is a
//! header; blank lines and lines starting with `#` are skipped. Errors name the file,
//! line:column and the column (`t`, `x` or `y`).

use super::file::MAX_WAYPOINTS;
use std::path::Path;

/// Why a CSV reference was refused: where, and what.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}:{line}:{column}: {field}: {message}")]
pub struct CsvError {
    /// The file.
    pub path: String,
    /// 1-based line and column of the offending cell.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// The column's name (`t`, `x`, `y`, or `t, x, y` for a whole row).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// The rows `t, x, y` of the CSV text `text`, read from `path` (for messages).
pub fn parse(path: &Path, text: &str) -> Result<Vec<[f64; 3]>, CsvError> {
    let bad = |line: usize, column: usize, field: &str, message: String| CsvError {
        path: path.display().to_string(),
        line,
        column,
        field: field.into(),
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut rows: Vec<[f64; 3]> = Vec::new();
    let mut seen_first = false;
    let mut record = csv::StringRecord::new();
    loop {
        let more = reader.read_record(&mut record).map_err(|e| {
            let line = e.position().map_or(1, |p| p.line() as usize);
            bad(line, 1, "t, x, y", format!("not CSV: {e}"))
        })?;
        if !more {
            break;
        }
        let line = record.position().map_or(1, |p| p.line() as usize);
        if record.iter().all(str::is_empty) || record.get(0).is_some_and(|c| c.starts_with('#')) {
            continue; // a line of blanks, or a comment indented past the `#` rule of csv
        }
        let numbers: Vec<Option<f64>> = record.iter().map(|c| c.parse().ok()).collect();
        if !seen_first && numbers.iter().all(Option::is_none) {
            seen_first = true;
            continue; // the header: the first line that is not a comment, if not numbers
        }
        seen_first = true;
        if record.len() != 3 {
            return Err(bad(
                line,
                1,
                "t, x, y",
                format!("a row is t, x, y: got {} columns", record.len()),
            ));
        }
        let raw_line = text.lines().nth(line.saturating_sub(1)).unwrap_or("");
        let mut row = [0.0; 3];
        for (k, (cell, value)) in record.iter().zip(&numbers).enumerate() {
            let name = ["t", "x", "y"][k];
            match value {
                Some(v) if v.is_finite() => row[k] = *v,
                _ => {
                    return Err(bad(
                        line,
                        cell_column(raw_line, k),
                        name,
                        format!("must be a finite number, got `{cell}`"),
                    ))
                }
            }
        }
        if rows.len() >= MAX_WAYPOINTS {
            return Err(bad(line, 1, "t", format!("at most {MAX_WAYPOINTS} rows")));
        }
        if let Some(prev) = rows.last().map(|r| r[0]) {
            if row[0] <= prev {
                return Err(bad(
                    line,
                    1,
                    "t",
                    format!("times must increase: {} after {prev}", row[0]),
                ));
            }
        }
        rows.push(row);
    }
    if rows.len() < 2 {
        return Err(bad(1, 1, "t, x, y", "give at least two rows".into()));
    }
    Ok(rows)
}

/// The 1-based column (in characters) where cell `k` of `line` starts, past its leading
/// blanks; commas inside double quotes do not separate cells.
fn cell_column(line: &str, k: usize) -> usize {
    let mut cell = 0;
    let mut quoted = false;
    let mut start = 0;
    for (i, c) in line.char_indices() {
        if cell == k {
            start = i;
            break;
        }
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => {
                cell += 1;
                if cell == k {
                    start = i + 1;
                    break;
                }
            }
            _ => {}
        }
    }
    let rest = &line[start..];
    let lead = rest.len() - rest.trim_start().len();
    line[..start + lead].chars().count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &str) -> Result<Vec<[f64; 3]>, CsvError> {
        parse(Path::new("ref.csv"), text)
    }

    #[test]
    fn a_header_comments_and_blank_lines_are_skipped() {
        let got = rows("# a figure\nt, x, y\n\n  # indented\n0, 0, 0\n1.5,\"2\", 3\r\n").unwrap();
        assert_eq!(got, vec![[0.0, 0.0, 0.0], [1.5, 2.0, 3.0]]);
    }

    #[test]
    fn a_bad_cell_is_named_with_its_line_and_column() {
        let e = rows("t,x,y\n0,0,0\n1, 2, oops\n").unwrap_err();
        assert_eq!((e.line, e.column, e.field.as_str()), (3, 7, "y"));
        assert_eq!(
            e.to_string(),
            "ref.csv:3:7: y: must be a finite number, got `oops`"
        );
        let e = rows("0,0,0\n0,1,1\n").unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (2, "t"));
        let e = rows("0,0\n").unwrap_err();
        assert!(e.message.contains("2 columns"), "{e}");
        let e = rows("0,0,0\n").unwrap_err();
        assert!(e.message.contains("at least two rows"), "{e}");
        assert_eq!(cell_column("\"a,b\", 1, 2", 1), 8);
    }
}
