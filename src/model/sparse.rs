//! Compressed sparse rows: the storage for transition and observation
//! functions.
//!
//! A POMDP's `T(s' | s, a)` and `O(o | s', a)` are stored per action as a
//! [`SparseMatrix`] in compressed-sparse-row form: one row per source index,
//! each row sorted by column, no duplicate columns and no explicit zeros.
//! Products reach ~50,000 states, so no dense `|S| × |S|` matrix is ever built.

/// A read-only view of one sparse row: parallel slices of columns and values,
/// sorted by column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row<'a> {
    /// Column indices, strictly increasing.
    pub cols: &'a [u32],
    /// The value at each column, non-zero.
    pub vals: &'a [f64],
}

impl<'a> Row<'a> {
    /// The number of stored entries.
    pub fn len(&self) -> usize {
        self.cols.len()
    }

    /// Whether the row stores no entry.
    pub fn is_empty(&self) -> bool {
        self.cols.is_empty()
    }

    /// Iterates over `(column, value)` pairs in column order.
    pub fn iter(&self) -> impl Iterator<Item = (u32, f64)> + 'a {
        self.cols.iter().copied().zip(self.vals.iter().copied())
    }

    /// The sum of the row's values.
    pub fn sum(&self) -> f64 {
        self.vals.iter().sum()
    }

    /// The value at `col`, zero when absent (binary search).
    pub fn get(&self, col: u32) -> f64 {
        match self.cols.binary_search(&col) {
            Ok(i) => self.vals[i],
            Err(_) => 0.0,
        }
    }

    /// `Σ_j row[j] · x[j]`.
    pub fn dot(&self, x: &[f64]) -> f64 {
        self.iter().map(|(j, v)| v * x[j as usize]).sum()
    }
}

/// A matrix in compressed-sparse-row form.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SparseMatrix {
    n_cols: usize,
    /// `offsets[i]..offsets[i + 1]` are row `i`'s entries; `len = n_rows + 1`.
    offsets: Vec<usize>,
    cols: Vec<u32>,
    vals: Vec<f64>,
}

impl SparseMatrix {
    /// Builds a matrix from rows of `(column, value)` entries in any order.
    ///
    /// Entries of the same column are summed, zeros are dropped and each row
    /// is sorted. Columns must be `< n_cols` (checked in debug builds; model
    /// loaders validate names before they get here).
    pub fn from_rows<R, I>(n_cols: usize, rows: R) -> SparseMatrix
    where
        R: IntoIterator<Item = I>,
        I: IntoIterator<Item = (u32, f64)>,
    {
        let mut m = SparseMatrix {
            n_cols,
            offsets: vec![0],
            cols: Vec::new(),
            vals: Vec::new(),
        };
        let mut buf: Vec<(u32, f64)> = Vec::new();
        for row in rows {
            buf.clear();
            buf.extend(row);
            m.push_row(&mut buf);
        }
        m
    }

    /// Appends one row, given as unsorted `(column, value)` entries (the
    /// buffer is sorted in place).
    pub fn push_row(&mut self, entries: &mut [(u32, f64)]) {
        entries.sort_unstable_by_key(|&(c, _)| c);
        let mut last: Option<u32> = None;
        for &(c, v) in entries.iter() {
            debug_assert!((c as usize) < self.n_cols, "column {c} out of range");
            if last == Some(c) {
                *self.vals.last_mut().expect("a previous entry") += v;
            } else {
                self.cols.push(c);
                self.vals.push(v);
                last = Some(c);
            }
        }
        // Drop zeros that summing or the input produced.
        let start = *self.offsets.last().expect("offsets start with 0");
        let mut w = start;
        for r in start..self.cols.len() {
            if self.vals[r] != 0.0 {
                self.cols[w] = self.cols[r];
                self.vals[w] = self.vals[r];
                w += 1;
            }
        }
        self.cols.truncate(w);
        self.vals.truncate(w);
        self.offsets.push(w);
    }

    /// An empty matrix with `n_cols` columns and no rows, to fill with
    /// [`SparseMatrix::push_row`].
    pub fn with_cols(n_cols: usize) -> SparseMatrix {
        SparseMatrix {
            n_cols,
            offsets: vec![0],
            cols: Vec::new(),
            vals: Vec::new(),
        }
    }

    /// The identity matrix of size `n`.
    pub fn identity(n: usize) -> SparseMatrix {
        SparseMatrix::from_rows(n, (0..n as u32).map(|i| [(i, 1.0)]))
    }

    /// The number of rows.
    pub fn n_rows(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The number of columns.
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// The number of stored (non-zero) entries.
    pub fn nnz(&self) -> usize {
        self.cols.len()
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> Row<'_> {
        let (a, b) = (self.offsets[i], self.offsets[i + 1]);
        Row {
            cols: &self.cols[a..b],
            vals: &self.vals[a..b],
        }
    }

    /// Iterates over all rows in order.
    pub fn rows(&self) -> impl Iterator<Item = Row<'_>> {
        (0..self.n_rows()).map(move |i| self.row(i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_sorted_merged_and_zero_free() {
        let m = SparseMatrix::from_rows(
            4,
            vec![vec![(3, 0.5), (1, 0.25), (3, 0.25)], vec![(2, 0.0)]],
        );
        assert_eq!(m.n_rows(), 2);
        assert_eq!(m.row(0).cols, &[1, 3]);
        assert_eq!(m.row(0).vals, &[0.25, 0.75]);
        assert!(m.row(1).is_empty());
        assert_eq!(m.row(0).get(3), 0.75);
        assert_eq!(m.row(0).get(2), 0.0);
        assert_eq!(m.nnz(), 2);
    }
}
