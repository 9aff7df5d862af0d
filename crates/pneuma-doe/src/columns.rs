//! runs.csv as typed columns, filled one record at a time: what the Python
//! bindings turn into numpy arrays, so that a sweep's records are never
//! all held at once and no number goes through text.

use crate::runner::RunRecord;
use crate::store::{self, Cell};
use crate::study::Study;

/// One column's cells, typed. The kind of a runs.csv column is fixed by
/// its place; a cell of another kind turns the column into `Mixed`.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Counts and 1-based numbers (run, noise, levels, solver counters);
    /// None is an empty cell.
    Whole(Vec<Option<u64>>),
    /// Real numbers in SI units; None is an empty cell.
    Real(Vec<Option<f64>>),
    /// Text (treatment, status, reason).
    Text(Vec<String>),
    /// Cells of more than one kind (never made by the runner).
    Mixed(Vec<Cell>),
}

impl Column {
    /// An empty column of the kind of `cell`.
    fn like(cell: &Cell) -> Column {
        match cell {
            Cell::Whole(_) => Column::Whole(Vec::new()),
            Cell::Real(_) => Column::Real(Vec::new()),
            Cell::Text(_) => Column::Text(Vec::new()),
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        match self {
            Column::Whole(v) => v.len(),
            Column::Real(v) => v.len(),
            Column::Text(v) => v.len(),
            Column::Mixed(v) => v.len(),
        }
    }

    /// Whether the column has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell `i` (a copy; text cloned).
    pub fn cell(&self, i: usize) -> Option<Cell> {
        Some(match self {
            Column::Whole(v) => Cell::Whole(*v.get(i)?),
            Column::Real(v) => Cell::Real(*v.get(i)?),
            Column::Text(v) => Cell::Text(v.get(i)?.clone()),
            Column::Mixed(v) => v.get(i)?.clone(),
        })
    }

    fn push(&mut self, cell: Cell) {
        match (&mut *self, cell) {
            (Column::Whole(v), Cell::Whole(n)) => v.push(n),
            (Column::Real(v), Cell::Real(x)) => v.push(x),
            (Column::Text(v), Cell::Text(t)) => v.push(t),
            (Column::Mixed(v), c) => v.push(c),
            (_, c) => {
                let mut cells: Vec<Cell> = (0..self.len()).filter_map(|i| self.cell(i)).collect();
                cells.push(c);
                *self = Column::Mixed(cells);
            }
        }
    }
}

/// runs.csv ([`store::header`], [`store::cells`]) as columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    names: Vec<String>,
    columns: Vec<Option<Column>>,
    rows: usize,
}

impl Columns {
    /// No rows yet, the columns of the study's runs.csv.
    pub fn new(study: &Study) -> Columns {
        let names = store::header(study);
        let columns = vec![None; names.len()];
        Columns {
            names,
            columns,
            rows: 0,
        }
    }

    /// Appends a record's rows (one per noise condition).
    pub fn push(&mut self, study: &Study, rec: &RunRecord) {
        for row in store::cells(study, rec) {
            for (slot, cell) in self.columns.iter_mut().zip(row) {
                slot.get_or_insert_with(|| Column::like(&cell)).push(cell);
            }
            self.rows += 1;
        }
    }

    /// The column names (runs.csv's header).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The columns, each with its name (None: no rows yet).
    pub fn iter(&self) -> impl Iterator<Item = (&str, Option<&Column>)> + '_ {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.columns.iter().map(Option::as_ref))
    }

    /// Row `i` as runs.csv writes it (bit-exact numbers).
    pub fn row_text(&self, i: usize) -> Vec<String> {
        self.columns
            .iter()
            .map(|c| {
                c.as_ref()
                    .and_then(|c| c.cell(i))
                    .map(|c| c.text())
                    .unwrap_or_default()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_hold_the_rows_of_store_and_turn_mixed_on_a_stray_kind() {
        let study = crate::test_studies::tiny_l4();
        let records = crate::chunks::run_all(&study, true);
        let mut cols = Columns::new(&study);
        for r in &records {
            cols.push(&study, r);
        }
        assert_eq!(cols.rows(), 4);
        for (i, r) in records.iter().enumerate() {
            assert_eq!(cols.row_text(i), store::rows(&study, r)[0]);
        }
        let (name, run) = cols.iter().next().unwrap();
        assert_eq!(name, "run");
        assert_eq!(
            run,
            Some(&Column::Whole(vec![Some(1), Some(2), Some(3), Some(4)]))
        );
        let mut c = Column::Whole(vec![Some(3)]);
        c.push(Cell::Real(Some(0.5)));
        assert_eq!(
            c,
            Column::Mixed(vec![Cell::Whole(Some(3)), Cell::Real(Some(0.5))])
        );
    }
}
