//! Design data: the runs of a designed experiment read from CSV (one row per run).
//!
//! Every bad cell is reported with its line and column, e.g.
//! `t7.csv: line 5 (run 4), column "G": "x" is not a number`.

use crate::table::Table;
use crate::{Error, Result};
use std::path::Path;

/// The runs of a designed experiment: factor settings and one response per run.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignData {
    /// Factor names, in column order (e.g. `["E", "G", "H"]`).
    pub factors: Vec<String>,
    /// Name of the response column (e.g. `angle_deg`).
    pub response: String,
    /// Run labels, from the `run` column, or 1, 2, ... when there is none.
    pub runs: Vec<String>,
    /// Factor settings, one row per run, in the order of `factors`.
    pub x: Vec<Vec<f64>>,
    /// Response values, one per run.
    pub y: Vec<f64>,
    /// Where the data came from (file name), used in messages.
    pub source: String,
    /// CSV line number of each run (header is line 1), used in messages.
    pub lines: Vec<usize>,
}

/// How to pick columns out of a CSV file.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    /// Response column; default: the last column that is not `run`.
    pub response: Option<String>,
    /// Factor columns; default: every column except the response and `run`.
    pub factors: Option<Vec<String>>,
}

impl DesignData {
    /// Build from memory; checks that shapes agree and values are finite.
    pub fn new(
        factors: Vec<String>,
        response: impl Into<String>,
        x: Vec<Vec<f64>>,
        y: Vec<f64>,
    ) -> Result<Self> {
        let n = y.len();
        if x.len() != n {
            return Err(Error::invalid(format!(
                "{} factor rows but {n} responses",
                x.len()
            )));
        }
        for (i, row) in x.iter().enumerate() {
            if row.len() != factors.len() {
                return Err(Error::invalid(format!(
                    "run {}: {} factor values, expected {}",
                    i + 1,
                    row.len(),
                    factors.len()
                )));
            }
        }
        let data = DesignData {
            factors,
            response: response.into(),
            runs: (1..=n).map(|i| i.to_string()).collect(),
            x,
            y,
            source: "data".into(),
            lines: (2..n + 2).collect(),
        };
        data.check_finite()?;
        Ok(data)
    }

    /// Read a CSV file with a header row; see [`DesignData::from_csv_str`].
    pub fn from_csv(path: impl AsRef<Path>, columns: &Columns) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::file("data file", path, e))?;
        Self::from_csv_str(&text, &path.display().to_string(), columns)
    }

    /// Parse CSV text: header row, then one run per row; `source` names it in messages.
    pub fn from_csv_str(text: &str, source: &str, columns: &Columns) -> Result<Self> {
        let table = Table::parse(text, source)?;
        let header = &table.header;
        let find = |name: &str| table.require(name);
        let run_col = header.iter().position(|h| h.eq_ignore_ascii_case("run"));
        let resp_col = match &columns.response {
            Some(r) => find(r)?,
            None => (0..header.len())
                .rev()
                .find(|&i| Some(i) != run_col)
                .ok_or_else(|| Error::invalid(format!("{source}: no response column")))?,
        };
        let fac_cols: Vec<usize> = match &columns.factors {
            Some(f) => f.iter().map(|n| find(n)).collect::<Result<_>>()?,
            None => (0..header.len())
                .filter(|&i| i != resp_col && Some(i) != run_col)
                .collect(),
        };
        if fac_cols.is_empty() {
            return Err(Error::invalid(format!("{source}: no factor columns")));
        }
        if fac_cols.contains(&resp_col) {
            return Err(Error::invalid(format!(
                "{source}: column \"{}\" is both a factor and the response",
                header[resp_col]
            )));
        }
        let mut data = DesignData {
            factors: fac_cols.iter().map(|&i| header[i].clone()).collect(),
            response: header[resp_col].clone(),
            runs: vec![],
            x: vec![],
            y: vec![],
            source: source.to_string(),
            lines: vec![],
        };
        for rec in &table.rows {
            let line = rec.line;
            let run = match run_col {
                Some(c) => table.cell(rec, c).to_string(),
                None => (data.runs.len() + 1).to_string(),
            };
            let cell = |c: usize| -> Result<f64> {
                let where_ = format!(
                    "{source}: line {line} (run {run}), column \"{}\"",
                    header[c]
                );
                match table.cell(rec, c) {
                    "" => Err(Error::invalid(format!("{where_}: missing value"))),
                    s => match s.parse::<f64>() {
                        Ok(v) if v.is_finite() => Ok(v),
                        _ => Err(Error::invalid(format!("{where_}: \"{s}\" is not a number"))),
                    },
                }
            };
            let row = fac_cols
                .iter()
                .map(|&c| cell(c))
                .collect::<Result<Vec<_>>>()?;
            data.y.push(cell(resp_col)?);
            data.x.push(row);
            data.runs.push(run);
            data.lines.push(line);
        }
        if data.y.is_empty() {
            return Err(Error::invalid(format!("{source}: no runs")));
        }
        Ok(data)
    }

    /// Number of runs.
    pub fn n_runs(&self) -> usize {
        self.y.len()
    }

    /// Index of a factor by name.
    pub fn factor_index(&self, name: &str) -> Option<usize> {
        self.factors.iter().position(|f| f == name)
    }

    /// "line L (run R)" for run index `i`, as used in messages.
    pub fn locate(&self, i: usize) -> String {
        format!(
            "{}: line {} (run {})",
            self.source, self.lines[i], self.runs[i]
        )
    }

    /// Check that every factor value lies within `[-limit, limit]` (coded units).
    pub fn check_coded(&self, limit: f64) -> Result<()> {
        for (i, row) in self.x.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if v.abs() > limit + 1e-9 {
                    return Err(Error::OutOfRange {
                        field: format!("{}, column \"{}\"", self.locate(i), self.factors[j]),
                        value: format!("{v}"),
                        range: format!("[-{limit}, {limit}] (coded levels)"),
                    });
                }
            }
        }
        Ok(())
    }

    fn check_finite(&self) -> Result<()> {
        for (i, row) in self.x.iter().enumerate() {
            for (j, v) in row.iter().chain(std::iter::once(&self.y[i])).enumerate() {
                if !v.is_finite() {
                    let col = self.factors.get(j).unwrap_or(&self.response);
                    return Err(Error::invalid(format!(
                        "{}, column \"{col}\": {v} is not finite",
                        self.locate(i)
                    )));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<DesignData> {
        DesignData::from_csv_str(text, "t.csv", &Columns::default())
    }

    #[test]
    fn defaults_pick_last_column_as_response() {
        let d = parse("run,A,B,y\n1,-1,1,3.5\n2,1,-1,4\n").unwrap();
        assert_eq!(d.factors, ["A", "B"]);
        assert_eq!(d.response, "y");
        assert_eq!(d.runs, ["1", "2"]);
        assert_eq!(d.x[1], [1.0, -1.0]);
    }

    #[test]
    fn bad_cells_name_line_and_column() {
        let e = parse("run,A,B,y\n1,-1,1,3.5\n2,1,,4\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3") && e.contains("\"B\"") && e.contains("missing"),
            "{e}"
        );
        let e = parse("run,A,B,y\n1,-1,x,3.5\n").unwrap_err().to_string();
        assert!(
            e.contains("line 2 (run 1)") && e.contains("\"B\"") && e.contains("\"x\""),
            "{e}"
        );
        let e = parse("run,A,B,y\n1,-1,1\n").unwrap_err().to_string();
        assert!(e.contains("column \"y\"") && e.contains("missing"), "{e}");
    }

    #[test]
    fn absent_response_is_named() {
        let c = Columns {
            response: Some("angle".into()),
            factors: None,
        };
        let e = DesignData::from_csv_str("A,y\n1,2\n", "t.csv", &c)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no column \"angle\""), "{e}");
    }

    #[test]
    fn coded_range_is_checked() {
        let d = parse("run,A,y\n1,-1,3\n2,1.5,4\n").unwrap();
        let e = d.check_coded(1.0).unwrap_err().to_string();
        assert!(
            e.contains("line 3 (run 2)") && e.contains("\"A\"") && e.contains("1.5"),
            "{e}"
        );
    }
}
