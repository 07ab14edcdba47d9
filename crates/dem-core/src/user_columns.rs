//! Per-sphere user data: named numeric columns (e.g. `calcite`, the calcite
//! volume fraction of a grain) that the engine keeps with the spheres, saves
//! in checkpoints and hands to the contact law when a contact forms or is
//! bonded ([`dem_contact::PairBodies`]).

use serde::{Deserialize, Serialize};

/// Named columns of one `f64` per sphere, stored row by row.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UserColumns {
    names: Vec<String>,
    /// Sphere i's values are `values[i·k .. (i+1)·k]`, k = number of columns.
    values: Vec<f64>,
}

impl UserColumns {
    /// The column names, in the order of each row.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Index of the column `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Sphere `i`'s values, one per column (NaN: not given).
    pub fn row(&self, i: usize) -> &[f64] {
        let k = self.names.len();
        &self.values[i * k..(i + 1) * k]
    }

    /// Sphere `i`'s value of column `name` (`None`: no such column).
    pub fn get(&self, i: usize, name: &str) -> Option<f64> {
        self.index_of(name).map(|k| self.row(i)[k])
    }

    /// A row of NaN for a new sphere.
    pub(crate) fn push_row(&mut self) {
        self.values.extend(std::iter::repeat_n(f64::NAN, self.names.len()));
    }

    /// A row of these values for a new sphere (one per column).
    pub(crate) fn push_values(&mut self, values: &[f64]) {
        debug_assert_eq!(values.len(), self.names.len());
        self.values.extend_from_slice(values);
    }

    /// Room for `rows` more rows.
    pub(crate) fn reserve(&mut self, rows: usize) {
        self.values.reserve(rows * self.names.len());
    }

    /// The same columns without rows.
    pub(crate) fn without_rows(&self) -> UserColumns {
        UserColumns { names: self.names.clone(), values: Vec::new() }
    }

    /// Appends the column `name` (NaN for the `spheres` spheres already
    /// stored) and returns its index.
    pub(crate) fn add_column(&mut self, name: &str, spheres: usize) -> usize {
        let k = self.names.len();
        let mut values = Vec::with_capacity(spheres * (k + 1));
        for i in 0..spheres {
            values.extend_from_slice(&self.values[i * k..(i + 1) * k]);
            values.push(f64::NAN);
        }
        self.values = values;
        self.names.push(name.to_string());
        k
    }

    /// Sets sphere `i`'s value of column `k`.
    pub(crate) fn set(&mut self, i: usize, k: usize, value: f64) {
        let width = self.names.len();
        self.values[i * width + k] = value;
    }
}

#[cfg(test)]
mod tests {
    use super::UserColumns;

    #[test]
    fn columns_added_later_leave_earlier_values_in_place() {
        let mut c = UserColumns::default();
        c.push_row();
        c.push_row();
        let calcite = c.add_column("calcite", 2);
        c.set(1, calcite, 0.25);
        let moisture = c.add_column("moisture", 2);
        c.set(0, moisture, 0.1);
        c.push_row();
        assert_eq!(c.names(), ["calcite", "moisture"]);
        assert!(c.row(0)[0].is_nan());
        assert_eq!((c.row(0)[1], c.get(1, "calcite"), c.get(1, "salt")), (0.1, Some(0.25), None));
        assert!(c.row(2).iter().all(|v| v.is_nan()));
    }
}
