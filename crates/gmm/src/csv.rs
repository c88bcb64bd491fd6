//! Reading a CSV of vectors (one per line, no header), for `train-prior gmm` and the benchmarks.

use pointlight_fileio::csv::CsvRows;
use pointlight_fileio::input::{read_text, Content};
use std::path::{Path, PathBuf};

/// The largest magnitude of a value: the EM sums squares of them, and 1e308 overflows.
pub const MAX_ABS_VALUE: f64 = 1e12;
/// The most columns a row may have: each component keeps a dimension² covariance.
pub const MAX_DIM: usize = 256;

/// A CSV problem, with the file and the 1-based line it was found on (0 when no line applies,
/// and then not shown).
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{}{}: {message}", path.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct CsvError {
    /// The file read.
    pub path: PathBuf,
    /// Line number, 1-based; 0 for the whole file.
    pub line: usize,
    /// What is wrong there.
    pub message: String,
}

/// Reads the file (capped and sniffed as every input is, [`read_text`]) into an N × D row-major
/// buffer; returns it with D. Blank lines are skipped; every other line must hold the same
/// number (at most [`MAX_DIM`]) of numbers within ±[`MAX_ABS_VALUE`] separated by commas.
pub fn read_vectors(path: &Path) -> Result<(Vec<f64>, usize), CsvError> {
    let text = read_text(path, Content::Text).map_err(|e| CsvError {
        path: path.to_path_buf(),
        line: 0,
        message: format!("cannot read: {e}"),
    })?;
    parse_vectors(&text, path)
}

/// [`read_vectors`] of a file's text; `path` names it in errors.
pub fn parse_vectors(text: &str, path: &Path) -> Result<(Vec<f64>, usize), CsvError> {
    let error = |line: usize, message: String| CsvError { path: path.to_path_buf(), line, message };
    let mut data = Vec::new();
    let mut dim = None;
    let mut rows = CsvRows::new(text, MAX_DIM);
    while let Some(row) = rows.next() {
        let row = row.map_err(|e| error(e.line, format!("more than {} values in a row", e.max)))?;
        for (column, field) in row.fields().enumerate() {
            let value: f64 = field
                .parse()
                .map_err(|_| error(row.line, format!("column {}: {field:?} is not a number", column + 1)))?;
            if value.is_nan() || value.abs() > MAX_ABS_VALUE {
                let message = format!("column {}: {value:e} is not within ±{MAX_ABS_VALUE:e}", column + 1);
                return Err(error(row.line, message));
            }
            data.push(value);
        }
        match dim {
            None => dim = Some(row.len()),
            Some(d) if d != row.len() => {
                return Err(error(row.line, format!("{} values, but the first row has {d}", row.len())));
            }
            Some(_) => {}
        }
    }
    let dim = dim.ok_or_else(|| error(0, "no vectors in the file".into()))?;
    Ok((data, dim))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn file(text: &str) -> tempfile::NamedTempFile {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(text.as_bytes()).unwrap();
        f
    }

    #[test]
    fn reads_rows_and_reports_bad_lines() {
        let f = file("1,2,3\n\n4, 5.5 ,-6e-1\n");
        assert_eq!(read_vectors(f.path()).unwrap(), (vec![1.0, 2.0, 3.0, 4.0, 5.5, -0.6], 3));
        let e = read_vectors(file("1,2\n3,x\n").path()).unwrap_err();
        assert_eq!((e.line, e.message.as_str()), (2, "column 2: \"x\" is not a number"));
        let e = read_vectors(file("1,2\n3,4,5\n").path()).unwrap_err();
        assert_eq!((e.line, e.message.as_str()), (2, "3 values, but the first row has 2"));
        let e = read_vectors(file("1,NaN\n").path()).unwrap_err();
        assert_eq!(e.line, 1);
        let e = read_vectors(file("\n\n").path()).unwrap_err();
        assert!(e.to_string().ends_with(": no vectors in the file") && !e.to_string().contains(":0:"), "{e}");
        assert_eq!(read_vectors(file("\n").path()).unwrap_err().message, "no vectors in the file");
        assert!(read_vectors(Path::new("/nonexistent/x.csv"))
            .unwrap_err()
            .to_string()
            .starts_with("/nonexistent/x.csv: cannot read"));
        // 1e308 overflowed the EM's sums (a panic); 100,000 columns an 80 GB covariance.
        let e = read_vectors(file("1,2\n3,1e308\n").path()).unwrap_err();
        assert_eq!((e.line, e.message.as_str()), (2, "column 2: 1e308 is not within ±1e12"));
        let wide = vec!["1"; 100_000].join(",");
        let e = read_vectors(file(&wide).path()).unwrap_err();
        assert_eq!((e.line, e.message.as_str()), (1, "more than 256 values in a row"));
        assert!(read_vectors(file("1,2\0\n").path()).unwrap_err().message.contains("cannot read"));
    }
}
