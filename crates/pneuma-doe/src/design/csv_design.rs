//! A user's own design read from CSV text.
//!
//! Format: the header row names the factors; every further row is one run and
//! every cell a **1-based** level index (a positive integer). Whitespace
//! around cells is ignored; so are blank lines. Each column's level count is
//! the largest level that appears in it.
//!
//! ```text
//! P1,P2,P3,P4
//! 1,1,1,1
//! 1,2,2,2
//! ```
//!
//! Validation errors name the data row (1-based, the header not counted) and
//! the column (1-based, with its header name).

use serde::Serialize;

use super::{Design, DesignError};

/// A design read from CSV: factor names plus the level matrix.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CsvDesign {
    /// Factor names from the header, in column order.
    pub factor_names: Vec<String>,
    /// The runs, one per data row.
    pub design: Design,
}

/// Parses and validates a design given as CSV text.
pub fn read_csv_design(text: &str) -> Result<CsvDesign, DesignError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let syntax = |e: csv::Error| DesignError::CsvSyntax {
        line: e.position().map_or(0, |p| p.line() as usize),
        message: e.to_string(),
    };
    let header = reader.headers().map_err(syntax)?.clone();
    let names: Vec<String> = header.iter().map(str::to_string).collect();
    if names.is_empty() || (names.len() == 1 && names[0].is_empty()) {
        return Err(DesignError::CsvEmpty("no header row".into()));
    }
    for (j, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(DesignError::CsvHeader {
                column: j + 1,
                reason: "empty factor name".into(),
            });
        }
        if let Some(first) = names[..j].iter().position(|n| n == name) {
            return Err(DesignError::CsvHeader {
                column: j + 1,
                reason: format!("factor name {name:?} repeats column {}", first + 1),
            });
        }
    }

    let mut rows: Vec<Vec<usize>> = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(syntax)?;
        let row = i + 1;
        if record.len() != names.len() {
            return Err(DesignError::CsvRagged {
                row,
                expected: names.len(),
                found: record.len(),
            });
        }
        let cells = record
            .iter()
            .enumerate()
            .map(|(j, cell)| parse_level(cell, row, j, &names[j]))
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(cells);
    }
    if rows.is_empty() {
        return Err(DesignError::CsvEmpty("header but no runs".into()));
    }
    let design = Design::from_rows_infer_levels("csv", &rows)?;
    Ok(CsvDesign {
        factor_names: names,
        design,
    })
}

fn parse_level(cell: &str, row: usize, j: usize, name: &str) -> Result<usize, DesignError> {
    let fail = |reason: &str| DesignError::CsvCell {
        row,
        column: j + 1,
        name: name.to_string(),
        value: cell.to_string(),
        reason: reason.to_string(),
    };
    if cell.is_empty() {
        return Err(fail("empty cell"));
    }
    match cell.parse::<i64>() {
        Ok(0) => Err(fail("level 0: levels are 1-based")),
        Ok(l) if l < 0 => Err(fail("negative level")),
        Ok(l) => usize::try_from(l).map_err(|_| fail("level too large")),
        Err(_) if cell.parse::<f64>().is_ok() => Err(fail("not an integer level index")),
        Err(_) => Err(fail("not a number")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_design() {
        let d = read_csv_design("P1, P2 ,P3\n1,1,1\n1,2,2\n2,1,2\n\n2,2,3\n").unwrap();
        assert_eq!(d.factor_names, ["P1", "P2", "P3"]);
        assert_eq!(d.design.n_runs(), 4);
        assert_eq!(d.design.level_counts(), [2, 2, 3]);
        assert_eq!(d.design.column(2).unwrap(), [1, 2, 2, 3]);
    }

    fn cell_err(text: &str) -> (usize, usize, String, String) {
        match read_csv_design(text) {
            Err(DesignError::CsvCell {
                row,
                column,
                name,
                reason,
                ..
            }) => (row, column, name, reason),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn cell_errors_name_row_and_column() {
        let (r, c, n, why) = cell_err("A,B\n1,1\n2,1.5\n");
        assert_eq!((r, c, n.as_str()), (2, 2, "B"));
        assert!(why.contains("integer"));
        let (r, c, _, why) = cell_err("A,B\n1,1\n0,2\n");
        assert_eq!((r, c), (2, 1));
        assert!(why.contains("level 0"));
        let (_, _, _, why) = cell_err("A,B\n1,x\n");
        assert!(why.contains("not a number"));
        let (_, _, _, why) = cell_err("A,B\n1,-2\n");
        assert!(why.contains("negative"));
        let (r, c, _, why) = cell_err("A,B\n1,\n");
        assert_eq!((r, c), (1, 2));
        assert!(why.contains("empty"));
        let msg = read_csv_design("A,B\n1,1\n2,1.5\n")
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("row 2") && msg.contains("column 2") && msg.contains("\"B\""),
            "{msg}"
        );
    }

    #[test]
    fn structural_errors() {
        assert_eq!(
            read_csv_design("A,B\n1,1\n1,2,3\n"),
            Err(DesignError::CsvRagged {
                row: 2,
                expected: 2,
                found: 3
            })
        );
        assert!(matches!(
            read_csv_design("A,B\n1\n"),
            Err(DesignError::CsvRagged {
                row: 1,
                found: 1,
                ..
            })
        ));
        assert!(matches!(read_csv_design(""), Err(DesignError::CsvEmpty(_))));
        assert!(matches!(
            read_csv_design("A,B\n"),
            Err(DesignError::CsvEmpty(_))
        ));
        assert!(matches!(
            read_csv_design("A,A\n1,1\n"),
            Err(DesignError::CsvHeader { column: 2, .. })
        ));
        assert!(matches!(
            read_csv_design("A,,C\n1,1,1\n"),
            Err(DesignError::CsvHeader { column: 2, .. })
        ));
    }
}
