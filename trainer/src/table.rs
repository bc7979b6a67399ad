//! Results tables: the same rows written as Markdown (for people) and CSV
//! (for tools), and a suite's three files written together.

use anyhow::Result;
use recna::io::write_atomic;
use std::path::Path;

/// A Markdown table; `align` has one letter a column, `l` (left) or `r`
/// (right, for numbers).
pub fn markdown(headers: &[&str], align: &str, rows: &[Vec<String>]) -> String {
    let mut s = format!("| {} |\n|", headers.join(" | "));
    for a in align.chars() {
        s.push_str(if a == 'r' { "---:|" } else { "---|" });
    }
    s.push('\n');
    for r in rows {
        s.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    s
}

/// A CSV table (the cells hold no commas: arena names and numbers).
pub fn csv(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = headers.iter().map(|h| field(h)).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&r.iter().map(|c| field(c)).collect::<Vec<_>>().join(","));
        s.push('\n');
    }
    s
}

/// One CSV field (RFC 4180): quoted, with its quotes doubled, when it holds a
/// comma, a quote or a line break.
fn field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// Writes `table.md`, `table.csv` and `runs.json` into `out` (which exists).
pub fn write_suite(out: &Path, md: &str, csv: &str, json: &serde_json::Value) -> Result<()> {
    write_atomic(&out.join("table.md"), md.as_bytes())?;
    write_atomic(&out.join("table.csv"), csv.as_bytes())?;
    // Compact: a suite holds thousands of runs.
    write_atomic(&out.join("runs.json"), serde_json::to_string(json)?.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn markdown_and_csv_hold_the_same_cells() {
        let rows = vec![vec!["E1".to_string(), "1.5".to_string()]];
        assert_eq!(super::markdown(&["Arena", "x"], "lr", &rows), "| Arena | x |\n|---|---:|\n| E1 | 1.5 |\n");
        assert_eq!(super::csv(&["arena", "x"], &rows), "arena,x\nE1,1.5\n");
    }

    /// A cell with a comma or a quote stays one field.
    #[test]
    fn csv_quotes_fields_that_need_it() {
        let rows = vec![vec!["20 generated (Test, 3000-3019)".to_string(), "say \"hi\"".to_string()]];
        assert_eq!(
            super::csv(&["arena", "x"], &rows),
            "arena,x\n\"20 generated (Test, 3000-3019)\",\"say \"\"hi\"\"\"\n"
        );
    }
}
