//! Reading CSV tables: a header of column names, then rows; cells trimmed, `#` comment lines
//! and empty rows skipped. Errors name the source, the line and the column:
//! `runs.csv: line 5, column "G": "x" is not a number`.

use std::path::Path;

use crate::error::{Error, Result};

/// One row of a table: its line in the source (1 = the header) and its cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Line number in the source.
    pub line: usize,
    /// The cells, trimmed (a row may hold fewer or more cells than the header).
    pub cells: Vec<String>,
}

/// A CSV table read whole.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// What the table is called in errors (usually its path).
    pub source: String,
    /// The column names.
    pub header: Vec<String>,
    /// The rows, in file order.
    pub rows: Vec<Row>,
}

impl Table {
    /// Parse CSV text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Table> {
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(true)
            .from_reader(text.as_bytes());
        let header = rdr
            .headers()
            .map_err(|e| Error::invalid(format!("{source}: header: {e}")))?
            .iter()
            .map(String::from)
            .collect();
        let mut rows = vec![];
        // a record's line: the newlines up to the end of the record (the reader's position
        // after it), so that the comment and blank lines the reader skipped are counted
        let (mut counted_to, mut newlines) = (0usize, 0usize);
        let mut rec = csv::StringRecord::new();
        while rdr
            .read_record(&mut rec)
            .map_err(|e| Error::invalid(format!("{source}: {e}")))?
        {
            let end = (rdr.position().byte() as usize).clamp(counted_to, text.len());
            newlines += text.as_bytes()[counted_to..end]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            counted_to = end;
            let unterminated = !text[..end].ends_with('\n');
            if rec.iter().all(str::is_empty) {
                continue;
            }
            rows.push(Row {
                line: newlines + usize::from(unterminated),
                cells: rec.iter().map(String::from).collect(),
            });
        }
        Ok(Table {
            source: source.to_string(),
            header,
            rows,
        })
    }

    /// Read the table at `path`; `role` names the file when it cannot be read (e.g. "data
    /// file").
    pub fn read(path: &Path, role: &str) -> Result<Table> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::file(role, path, e))?;
        Table::parse(&text, &path.display().to_string())
    }

    /// The index of the column named `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The index of the column named `name`, or an error naming the source and its columns.
    pub fn require(&self, name: &str) -> Result<usize> {
        self.column(name).ok_or_else(|| {
            Error::invalid(format!(
                "{}: no column \"{name}\" (columns: {})",
                self.source,
                self.header.join(", ")
            ))
        })
    }

    /// Cell `c` of `row` ("" when the row is short).
    pub fn cell<'a>(&self, row: &'a Row, c: usize) -> &'a str {
        row.cells.get(c).map_or("", String::as_str)
    }

    /// Where cell `c` of `row` is, for errors: `source: line N, column "name"`.
    pub fn at(&self, row: &Row, c: usize) -> String {
        let name = self.header.get(c).map_or("?", String::as_str);
        format!("{}: line {}, column \"{name}\"", self.source, row.line)
    }

    /// Cell `c` of `row` as a number (`NaN` and `inf` included: callers that need a finite
    /// value check it); the error names the cell.
    pub fn number(&self, row: &Row, c: usize) -> Result<f64> {
        match self.cell(row, c) {
            "" => Err(Error::invalid(format!(
                "{}: missing value",
                self.at(row, c)
            ))),
            s => s.parse::<f64>().map_err(|_| {
                Error::invalid(format!("{}: \"{s}\" is not a number", self.at(row, c)))
            }),
        }
    }

    /// Cell `c` of `row` as a non-negative integer; the error names the cell.
    pub fn integer(&self, row: &Row, c: usize) -> Result<u64> {
        let s = self.cell(row, c);
        s.parse::<u64>()
            .map_err(|_| Error::invalid(format!("{}: \"{s}\" is not an integer", self.at(row, c))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_keep_their_lines_and_cells_name_themselves() {
        let t = Table::parse("a, b\n# note\n1, x\n\n,\n2,3,4\n", "t.csv").unwrap();
        assert_eq!(t.header, ["a", "b"]);
        assert_eq!(t.rows.len(), 2);
        assert_eq!((t.rows[0].line, t.rows[1].line), (3, 6));
        assert_eq!(t.number(&t.rows[0], 0).unwrap(), 1.0);
        let e = t.number(&t.rows[0], 1).unwrap_err().to_string();
        assert!(
            e.contains("t.csv: line 3, column \"b\": \"x\" is not a number"),
            "{e}"
        );
        assert_eq!(t.integer(&t.rows[1], 2).unwrap(), 4);
        let last = Table::parse("a\n1\n\n2", "u.csv").unwrap();
        assert_eq!(last.rows.iter().map(|r| r.line).collect::<Vec<_>>(), [2, 4]);
        let e = t.require("c").unwrap_err().to_string();
        assert!(e.contains("t.csv: no column \"c\" (columns: a, b)"), "{e}");
    }
}
