//! Crash-safe file writing.
//!
//! Two patterns are provided:
//! - [`write_atomically`] replaces a whole file at once: the content goes to a
//!   hidden temporary file in the same directory, which is fsynced and then
//!   renamed over the target, so readers see either the old or the new file,
//!   never a half-written one.
//! - [`SeriesWriter`] appends rows of a long time series to `NAME.partial`
//!   and gives the file its final name only in [`SeriesWriter::finish`], so a
//!   crashed run leaves only the `.partial` file behind. A restarted run can
//!   continue the same file with [`SeriesWriter::resume`].

use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use super::csv::{check_header, write_header, write_row};

/// Error of any output writer; every variant names the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The operating system reported an I/O error while writing `path`.
    #[error("I/O error on output file {}: {source}", path.display())]
    Io {
        /// File that was being written (or its temporary sibling).
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: io::Error,
    },
    /// The data given to a writer is inconsistent (for example a field whose
    /// length differs from the number of points), or an existing file cannot
    /// be resumed.
    #[error("invalid output for {}: {message}", path.display())]
    Invalid {
        /// File that was to be written.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl OutputError {
    /// An [`OutputError::Io`] for `path`.
    pub fn io(path: &Path, source: io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), source }
    }

    /// An [`OutputError::Invalid`] for `path`.
    pub fn invalid(path: &Path, message: impl Into<String>) -> Self {
        Self::Invalid { path: path.to_path_buf(), message: message.into() }
    }
}

/// Removes the temporary file when dropped, unless disarmed (also on panic).
struct TempGuard<'a> {
    path: &'a Path,
    armed: bool,
}

impl Drop for TempGuard<'_> {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(self.path);
        }
    }
}

/// Writes `path` atomically: `write` fills a temporary file
/// `.NAME.<pid>-<n>.partial` in the same directory, which is then flushed,
/// fsynced and renamed over `path`.
///
/// An interrupted run therefore never leaves a file under `path` that looks
/// complete but is not. If `write` (or any later step) fails, the temporary
/// file is removed and the previous content of `path`, if any, is kept. The
/// containing directory is fsynced afterwards on a best-effort basis.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> Result<(), OutputError> {
    let tmp = temp_path(path)?;
    let mut guard = TempGuard { path: &tmp, armed: true };
    let result = (|| -> io::Result<()> {
        let file = File::create(&tmp)?;
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    match result {
        Ok(()) => {
            guard.armed = false;
            sync_parent_dir(path);
            Ok(())
        }
        Err(e) => Err(OutputError::io(path, e)),
    }
}

/// Unique hidden temporary name next to `path`.
fn temp_path(path: &Path) -> Result<PathBuf, OutputError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| OutputError::invalid(path, "output path has no file name"))?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}-{n}.partial", std::process::id()));
    Ok(path.with_file_name(tmp_name))
}

/// The file `NAME` whose temporary file (as made by [`write_atomically`]) is
/// named `file_name`, i.e. `file_name` = `.NAME.<pid>-<n>.partial`; `None`
/// for any other name.
pub(crate) fn temporary_target(file_name: &str) -> Option<&str> {
    let inner = file_name.strip_prefix('.')?.strip_suffix(".partial")?;
    let (name, tag) = inner.rsplit_once('.')?;
    let (pid, n) = tag.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(pid) && digits(n) && !name.is_empty()).then_some(name)
}

/// Fsyncs the directory containing `path` so that a rename is durable.
/// Best effort: not every platform allows opening a directory.
fn sync_parent_dir(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// `path` with `.partial` appended to its file name.
pub(crate) fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_os_string();
    s.push(".partial");
    PathBuf::from(s)
}

/// Rows buffered before they are handed to the operating system.
const FLUSH_ROWS: usize = 256;
/// Longest time rows stay buffered in the process.
const FLUSH_INTERVAL: Duration = Duration::from_secs(2);

/// Append-only CSV time series that survives a crash honestly.
///
/// While running, rows go to `NAME.partial` (for a final path `NAME`); they
/// are handed to the operating system every 256 rows or every two
/// seconds, so a killed process loses at most that much.
/// [`SeriesWriter::finish`] renames the file to `NAME`; a crashed run leaves
/// only `NAME.partial`. The first column is meant to be the time (s): it is
/// what [`SeriesWriter::resume`] truncates on.
///
/// Values are written with [`super::csv::format_f64`], so they read back
/// bit-exactly.
#[derive(Debug)]
pub struct SeriesWriter {
    final_path: PathBuf,
    partial_path: PathBuf,
    out: BufWriter<File>,
    columns: usize,
    unflushed_rows: usize,
    last_flush: Instant,
    last_time: Option<f64>,
}

impl SeriesWriter {
    /// Starts a new series at `final_path` with the given column names
    /// (which must not contain `,`, `"` or line breaks).
    ///
    /// An existing `NAME.partial` is overwritten, and a stale complete file
    /// `NAME` from an earlier run is removed, so that only data of this run
    /// can ever look complete.
    pub fn create(final_path: impl AsRef<Path>, header: &[&str]) -> Result<Self, OutputError> {
        let final_path = final_path.as_ref().to_path_buf();
        check_header(&final_path, header)?;
        let partial = partial_path(&final_path);
        match fs::remove_file(&final_path) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(OutputError::io(&final_path, e)),
        }
        let file = File::create(&partial).map_err(|e| OutputError::io(&partial, e))?;
        let mut writer = Self::from_file(final_path, partial, file, header.len());
        write_header(&mut writer.out, header).map_err(|e| OutputError::io(&writer.partial_path, e))?;
        writer.flush()?;
        Ok(writer)
    }

    /// Continues the series of an interrupted (or finished) run at
    /// `final_path`, keeping its rows up to time `after_time` (s).
    ///
    /// The file used is `NAME.partial`; if only a finished `NAME` exists it
    /// is moved back to `NAME.partial`; if neither exists the series is lost
    /// and [`OutputError::Invalid`] is returned (a new file would start in
    /// the middle of the run). The existing header must equal `header`,
    /// otherwise [`OutputError::Invalid`] is returned and nothing is changed.
    /// The file is cut at the first row whose first column is greater than
    /// `after_time`, or that is incomplete (no line end, as left by a crash
    /// mid-write), unparsable or of the wrong width; new rows are appended
    /// after the rows kept ([`SeriesWriter::last_time`] gives the last one's time).
    pub fn resume(final_path: impl AsRef<Path>, header: &[&str], after_time: f64) -> Result<Self, OutputError> {
        let final_path = final_path.as_ref().to_path_buf();
        check_header(&final_path, header)?;
        let partial = partial_path(&final_path);
        if !partial.exists() {
            if !final_path.exists() {
                return Err(OutputError::invalid(
                    &partial,
                    format!("cannot resume: the series up to t = {after_time} s is missing"),
                ));
            }
            fs::rename(&final_path, &partial).map_err(|e| OutputError::io(&final_path, e))?;
        }
        let io_err = |e| OutputError::io(&partial, e);
        let keep = {
            let file = File::open(&partial).map_err(io_err)?;
            kept_length(&partial, BufReader::new(file), header, after_time)?
        };
        let file = OpenOptions::new().write(true).open(&partial).map_err(io_err)?;
        file.set_len(keep.bytes).map_err(io_err)?;
        file.sync_all().map_err(io_err)?;
        drop(file);
        let file = OpenOptions::new().append(true).open(&partial).map_err(io_err)?;
        let mut writer = Self::from_file(final_path, partial, file, header.len());
        writer.last_time = keep.last_time;
        if !keep.has_header {
            write_header(&mut writer.out, header).map_err(|e| OutputError::io(&writer.partial_path, e))?;
            writer.flush()?;
        }
        Ok(writer)
    }

    fn from_file(final_path: PathBuf, partial_path: PathBuf, file: File, columns: usize) -> Self {
        Self {
            final_path,
            partial_path,
            out: BufWriter::new(file),
            columns,
            unflushed_rows: 0,
            last_flush: Instant::now(),
            last_time: None,
        }
    }

    /// Appends one row; it must have as many values as the header has
    /// columns.
    pub fn write_row(&mut self, row: &[f64]) -> Result<(), OutputError> {
        if row.len() != self.columns {
            return Err(OutputError::invalid(
                &self.partial_path,
                format!("row has {} values, header has {} columns", row.len(), self.columns),
            ));
        }
        write_row(&mut self.out, row).map_err(|e| OutputError::io(&self.partial_path, e))?;
        self.last_time = row.first().copied();
        self.unflushed_rows += 1;
        if self.unflushed_rows >= FLUSH_ROWS || self.last_flush.elapsed() >= FLUSH_INTERVAL {
            self.out.flush().map_err(|e| OutputError::io(&self.partial_path, e))?;
            self.unflushed_rows = 0;
            self.last_flush = Instant::now();
        }
        Ok(())
    }

    /// Hands all buffered rows to the operating system and fsyncs the file.
    /// Call it when writing a checkpoint, so that the rows up to the
    /// checkpoint time are on disk when the checkpoint is.
    pub fn flush(&mut self) -> Result<(), OutputError> {
        let io_err = |e| OutputError::io(&self.partial_path, e);
        self.out.flush().map_err(io_err)?;
        self.out.get_ref().sync_data().map_err(io_err)?;
        self.unflushed_rows = 0;
        self.last_flush = Instant::now();
        Ok(())
    }

    /// Flushes, fsyncs and renames `NAME.partial` to `NAME`; returns the
    /// final path.
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        self.flush()?;
        let Self { final_path, partial_path, out, .. } = self;
        drop(out);
        fs::rename(&partial_path, &final_path).map_err(|e| OutputError::io(&final_path, e))?;
        sync_parent_dir(&final_path);
        Ok(final_path)
    }

    /// Name the series gets once finished.
    pub fn final_path(&self) -> &Path {
        &self.final_path
    }

    /// Name of the file being written (`NAME.partial`).
    pub fn partial_path(&self) -> &Path {
        &self.partial_path
    }

    /// First column (the time, s) of the last row written or kept; `None`
    /// while the series has no row.
    pub fn last_time(&self) -> Option<f64> {
        self.last_time
    }
}

/// What of an existing series file [`SeriesWriter::resume`] keeps.
struct Kept {
    bytes: u64,
    has_header: bool,
    last_time: Option<f64>,
}

/// Scans a series file and returns the length of its valid prefix: the
/// header and the complete rows up to the first one after `after_time`.
fn kept_length(path: &Path, mut reader: impl BufRead, header: &[&str], after_time: f64) -> Result<Kept, OutputError> {
    let mut line = Vec::new();
    let n = reader.read_until(b'\n', &mut line).map_err(|e| OutputError::io(path, e))?;
    if n == 0 || line.last() != Some(&b'\n') {
        // Crashed before the header was complete: start over.
        return Ok(Kept { bytes: 0, has_header: false, last_time: None });
    }
    let found = String::from_utf8_lossy(&line[..n - 1]);
    let expected = header.join(",");
    if found != expected {
        return Err(OutputError::invalid(path, format!("cannot resume: header is `{found}`, expected `{expected}`")));
    }
    let mut bytes = n as u64;
    let mut last_time = None;
    loop {
        line.clear();
        let n = reader.read_until(b'\n', &mut line).map_err(|e| OutputError::io(path, e))?;
        if n == 0 || line.last() != Some(&b'\n') {
            break;
        }
        let Some(time) = kept_row_time(&line[..n - 1], header.len(), after_time) else { break };
        bytes += n as u64;
        last_time = Some(time);
    }
    Ok(Kept { bytes, has_header: true, last_time })
}

/// The time of a row (without line end) that is well formed and not after
/// `after_time`; `None` for any other row.
fn kept_row_time(line: &[u8], columns: usize, after_time: f64) -> Option<f64> {
    let text = std::str::from_utf8(line).ok()?;
    let mut values = text.split(',');
    let time = values.next()?.parse::<f64>().ok()?;
    let rest_ok = values.try_fold(1usize, |count, v| v.parse::<f64>().ok().map(|_| count + 1));
    (rest_ok == Some(columns) && time.partial_cmp(&after_time) != Some(std::cmp::Ordering::Greater)).then_some(time)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    #[test]
    fn atomic_write_replaces_and_leaves_no_partial() {
        let dir = test_dir("atomic_ok");
        let path = dir.join("a.txt");
        write_atomically(&path, |w| w.write_all(b"first")).unwrap();
        write_atomically(&path, |w| w.write_all(b"second")).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "second");
        let names: Vec<_> = fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![OsString::from("a.txt")]);
    }

    #[test]
    fn atomic_write_failure_leaves_nothing() {
        let dir = test_dir("atomic_err");
        let path = dir.join("b.txt");
        let err = write_atomically(&path, |w| {
            w.write_all(b"partial content")?;
            Err(io::Error::other("simulated failure"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("b.txt"), "{err}");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);

        // An existing file is kept as it was.
        write_atomically(&path, |w| w.write_all(b"good")).unwrap();
        let _ = write_atomically(&path, |_| Err(io::Error::other("again")));
        assert_eq!(fs::read_to_string(&path).unwrap(), "good");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn temp_name_is_hidden_partial() {
        let tmp = temp_path(Path::new("out/x.vtp")).unwrap();
        let name = tmp.file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.starts_with(".x.vtp.") && name.ends_with(".partial"), "{name}");
        assert_eq!(tmp.parent(), Some(Path::new("out")));
    }

    #[test]
    fn series_finish_renames() {
        let dir = test_dir("series_finish");
        let path = dir.join("energy.csv");
        let mut w = SeriesWriter::create(&path, &["t", "e"]).unwrap();
        w.write_row(&[0.0, 1.5]).unwrap();
        w.write_row(&[0.1, 0.1 + 0.2]).unwrap();
        assert!(w.write_row(&[1.0]).is_err());
        assert!(dir.join("energy.csv.partial").exists());
        assert!(!path.exists());
        assert_eq!(w.finish().unwrap(), path);
        assert!(!dir.join("energy.csv.partial").exists());
        let text = fs::read_to_string(&path).unwrap();
        assert_eq!(text, "t,e\n0,1.5\n0.1,0.30000000000000004\n");
    }

    #[test]
    fn series_crash_leaves_partial_and_resume_truncates() {
        let dir = test_dir("series_resume");
        let path = dir.join("s.csv");
        let partial = dir.join("s.csv.partial");
        {
            let mut w = SeriesWriter::create(&path, &["t", "x"]).unwrap();
            for i in 0..10 {
                w.write_row(&[i as f64 * 0.5, i as f64]).unwrap();
            }
            // Dropped without finish(): a crashed run.
        }
        // Simulate a row torn by the crash.
        let mut f = OpenOptions::new().append(true).open(&partial).unwrap();
        f.write_all(b"5,1").unwrap();
        drop(f);
        assert!(!path.exists());

        // Header mismatch is refused and changes nothing.
        let before = fs::read(&partial).unwrap();
        assert!(SeriesWriter::resume(&path, &["t", "y"], 2.0).is_err());
        assert_eq!(fs::read(&partial).unwrap(), before);

        let mut w = SeriesWriter::resume(&path, &["t", "x"], 2.0).unwrap();
        assert_eq!(w.last_time(), Some(2.0));
        w.write_row(&[2.25, -1.0]).unwrap();
        w.finish().unwrap();
        let text = fs::read_to_string(&path).unwrap();
        assert_eq!(text, "t,x\n0,0\n0.5,1\n1,2\n1.5,3\n2,4\n2.25,-1\n");

        // Resuming a finished series reopens it.
        let mut w = SeriesWriter::resume(&path, &["t", "x"], 0.5).unwrap();
        assert!(!path.exists());
        w.write_row(&[0.75, 7.0]).unwrap();
        w.finish().unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "t,x\n0,0\n0.5,1\n0.75,7\n");
    }

    #[test]
    fn series_resume_refuses_a_missing_file_and_restarts_a_torn_header() {
        let dir = test_dir("series_fresh");
        let path = dir.join("n.csv");
        let e = SeriesWriter::resume(&path, &["t"], 1.0).unwrap_err().to_string();
        assert!(e.contains("n.csv.partial") && e.contains("missing"), "{e}");
        assert!(!dir.join("n.csv.partial").exists() && !path.exists(), "nothing is made");
        fs::write(dir.join("n.csv.partial"), "t").unwrap(); // torn header
        let w = SeriesWriter::resume(&path, &["t"], 1.0).unwrap();
        assert_eq!(w.last_time(), None);
        w.finish().unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "t\n");
    }

    #[test]
    fn temporary_names_are_recognised() {
        let tmp = temp_path(Path::new("out/final_state.csv")).unwrap();
        assert_eq!(temporary_target(tmp.file_name().unwrap().to_str().unwrap()), Some("final_state.csv"));
        for other in ["series.csv.partial", ".a.csv.partial", ".a.csv.12-x.partial", "a.csv.1-2.partial"] {
            assert_eq!(temporary_target(other), None, "{other}");
        }
    }
}
