//! Minimal CSV output of numeric tables with exactly round-tripping values.

use std::fmt;
use std::io::{self, Write};
use std::path::Path;

use super::atomic::{write_atomically, OutputError};

/// Displays an `f64` in the shortest form that parses back to the same bits.
///
/// Plain decimal notation is used for magnitudes in `[1e-4, 1e15)` and for
/// zero, scientific notation (`1.5e-7`) otherwise; non-finite values print
/// as `NaN`, `inf` and `-inf`, which Rust's, Python's and NumPy's parsers
/// accept.
#[derive(Clone, Copy, Debug)]
pub struct RoundTrip(pub f64);

impl fmt::Display for RoundTrip {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// Formats an `f64` so that parsing the text gives back the same value
/// exactly (see [`RoundTrip`]).
pub fn format_f64(x: f64) -> String {
    RoundTrip(x).to_string()
}

/// Checks that column names are non-empty and need no CSV quoting (no `,`,
/// `"` or line breaks) and that there is at least one.
pub(crate) fn check_header(path: &Path, header: &[&str]) -> Result<(), OutputError> {
    if header.is_empty() {
        return Err(OutputError::invalid(path, "CSV header has no columns"));
    }
    for name in header {
        if name.is_empty() || name.contains([',', '"', '\n', '\r']) {
            return Err(OutputError::invalid(path, format!("CSV column name `{name}` is empty or needs quoting")));
        }
    }
    Ok(())
}

/// Writes the header line `a,b,c\n`.
pub(crate) fn write_header(out: &mut impl Write, header: &[&str]) -> io::Result<()> {
    writeln!(out, "{}", header.join(","))
}

/// Writes one row of values separated by commas, ended by `\n`.
pub fn write_row(out: &mut impl Write, row: &[f64]) -> io::Result<()> {
    for (i, &x) in row.iter().enumerate() {
        if i > 0 {
            out.write_all(b",")?;
        }
        write!(out, "{}", RoundTrip(x))?;
    }
    out.write_all(b"\n")
}

/// Writes a whole CSV table to `path` atomically (see [`write_atomically`]):
/// a header line, then one line per row. Every row must have
/// `header.len()` values, otherwise [`OutputError::Invalid`] is returned and
/// no file is written.
pub fn write_csv<R: AsRef<[f64]>>(
    path: &Path,
    header: &[&str],
    rows: impl IntoIterator<Item = R>,
) -> Result<(), OutputError> {
    check_header(path, header)?;
    let mut bad_row = None;
    let result = write_atomically(path, |out| {
        write_header(out, header)?;
        for (i, row) in rows.into_iter().enumerate() {
            let row = row.as_ref();
            if row.len() != header.len() {
                bad_row = Some((i, row.len()));
                return Err(io::Error::other("row width mismatch"));
            }
            write_row(out, row)?;
        }
        Ok(())
    });
    if let Some((i, len)) = bad_row {
        return Err(OutputError::invalid(
            path,
            format!("row {i} has {len} values, header has {} columns", header.len()),
        ));
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    #[test]
    fn floats_round_trip_exactly() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            -2.5e-7,
            6.02214076e23,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -f64::MAX,
            1e15,
            9.999999999999998e14,
            1e-4,
            9.999999999999999e-5,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for x in values {
            let s = format_f64(x);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x} -> {s}");
            assert!(s.len() < 25, "{s}");
        }
        assert!(format_f64(f64::NAN).parse::<f64>().unwrap().is_nan());
        assert_eq!(format_f64(1e-7), "1e-7");
        assert_eq!(format_f64(0.25), "0.25");
    }

    #[test]
    fn write_csv_table() {
        let dir = test_dir("csv_table");
        let path = dir.join("t.csv");
        write_csv(&path, &["a", "b"], [vec![1.0, 2.0], vec![0.5, -3e-9]]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n1,2\n0.5,-3e-9\n");

        let err = write_csv(&dir.join("u.csv"), &["a", "b"], [[1.0]]).unwrap_err();
        assert!(matches!(err, OutputError::Invalid { .. }), "{err}");
        assert!(write_csv(&dir.join("v.csv"), &["a,b"], [[1.0]]).is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    }
}
