//! roost-io: the one guard every file roost writes goes through, and the
//! one size-capped reader every file roost reads goes through.
//!
//! **Writing** ([`OutputFile`], [`write()`], [`check_folder`]). The target is
//! resolved first (symbolic links followed, also a link to nothing), and
//! refused, before anything is written, when it resolves to something that
//! must never be replaced: a folder, a device (`/dev/null`, `/dev/full`), a
//! FIFO, a socket, a results store or any other SQLite database, or the
//! `-wal`, `-shm` or `-journal` file of one. The check looks at the file's
//! type without opening it; only a regular file is opened, to read the 16
//! bytes of an SQLite header, and opening a regular file never blocks. The
//! content goes to a new temporary file beside the target, which replaces
//! the target by a rename once it is complete and on disk: a target is
//! either replaced whole or left as it was, and a failed write (a full
//! disk) leaves no partial file.
//!
//! **Reading** ([`read_bounded`], [`read_text`]): at most a given number of
//! bytes, so that `/dev/zero` or a huge file is refused instead of filling
//! the memory.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use roost_core::{Classify, ErrorClass};

/// The first 16 bytes of every SQLite 3 database file.
const SQLITE_HEADER: &[u8; 16] = b"SQLite format 3\0";

/// The most bytes any input file roost reads may have (a scenario, a plan,
/// a reference file, a calibration target): far more than any needs.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Why a file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The target must not be written: nothing was.
    #[error("refusing to write {}: {why}", path.display())]
    Refused {
        /// The path as given.
        path: PathBuf,
        /// What it resolves to and why that is refused.
        why: String,
    },
    /// The operating system failed (the cause is in the message).
    #[error("{}: {cause}", path.display())]
    Os {
        /// The path as given.
        path: PathBuf,
        /// Its error.
        cause: std::io::Error,
    },
}

impl Classify for IoError {
    fn class(&self) -> ErrorClass {
        match self {
            IoError::Refused { .. } => ErrorClass::Input,
            IoError::Os { cause, .. } => cause.class(),
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            IoError::Refused { .. } => None,
            IoError::Os { cause, .. } => Some(cause),
        }
    }
}

fn os(path: &Path) -> impl FnOnce(std::io::Error) -> IoError + '_ {
    move |cause| IoError::Os {
        path: path.to_path_buf(),
        cause,
    }
}

/// Where writing `path` would land: the path with every symbolic link
/// followed, or, for a path that does not exist yet (or a link to one), its
/// nearest existing folder's real path joined with the rest.
pub fn resolve(path: &Path) -> std::io::Result<PathBuf> {
    if let Ok(real) = path.canonicalize() {
        return Ok(real);
    }
    let mut target = path.to_path_buf();
    // A dangling link: follow it by hand (bounded, as the kernel does).
    for _ in 0..40 {
        match std::fs::read_link(&target) {
            Ok(next) => {
                target = match target.parent() {
                    Some(dir) if next.is_relative() => dir.join(next),
                    _ => next,
                }
            }
            Err(_) => break,
        }
    }
    if target.file_name().is_none() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a file name",
        ));
    }
    // The nearest ancestor that exists, resolved; the missing rest appended.
    let mut rest = Vec::new();
    let mut base = target.as_path();
    loop {
        match base.parent() {
            Some(dir) => {
                rest.push(base.file_name().unwrap_or_default().to_owned());
                let dir = if dir.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    dir
                };
                if let Ok(real) = dir.canonicalize() {
                    let mut out = real;
                    for part in rest.iter().rev() {
                        out.push(part);
                    }
                    return Ok(out);
                }
                base = dir;
            }
            None => return Err(std::io::Error::from(std::io::ErrorKind::NotFound)),
        }
    }
}

/// What an existing path is, in words, if it is not a regular file: a
/// folder, a device, a FIFO (named pipe) or a socket.
pub fn special(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_block_device() || t.is_char_device() {
            return Some("a device");
        }
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    (!t.is_file()).then_some("not a regular file")
}

/// Whether the regular file at `real` is an SQLite database, and a roost
/// store (its application id, "Roos", at byte 68).
fn sqlite_kind(real: &Path) -> Option<&'static str> {
    let mut head = [0u8; 72];
    let n = std::fs::File::open(real)
        .and_then(|mut f| {
            let mut n = 0;
            while n < head.len() {
                match f.read(&mut head[n..])? {
                    0 => break,
                    k => n += k,
                }
            }
            Ok(n)
        })
        .ok()?;
    if n < 16 || &head[..16] != SQLITE_HEADER {
        return None;
    }
    let roost = n >= 72 && head[68..72] == 0x526f_6f73u32.to_be_bytes();
    Some(if roost {
        "an SQLite database (a roost results store)"
    } else {
        "an SQLite database"
    })
}

/// Checks that a file may be written at `path` (see the crate
/// documentation); returns where it lands.
pub fn check_file(path: &Path) -> Result<PathBuf, IoError> {
    let refuse = |why: String| IoError::Refused {
        path: path.to_path_buf(),
        why,
    };
    let real = resolve(path).map_err(os(path))?;
    let shown = if real.as_path() == path {
        String::new()
    } else {
        format!(" (it resolves to {})", real.display())
    };
    if let Ok(meta) = std::fs::metadata(&real) {
        if let Some(what) = special(&meta) {
            return Err(refuse(format!("it is {what}{shown}; choose a file path")));
        }
        if let Some(db) = sqlite_kind(&real) {
            return Err(refuse(format!(
                "it is {db}{shown}, which roost never overwrites; choose another path"
            )));
        }
    }
    // The journal files of a database.
    let name = real
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    for suffix in ["-wal", "-shm", "-journal"] {
        if let Some(base) = name.strip_suffix(suffix) {
            let db = real.with_file_name(base);
            if std::fs::metadata(&db).is_ok_and(|m| m.is_file()) && sqlite_kind(&db).is_some() {
                return Err(refuse(format!(
                    "it is the {suffix} file of the database {}{shown}; choose another path",
                    db.display()
                )));
            }
        }
    }
    Ok(real)
}

/// Checks that `path` may hold files roost writes: an existing folder, or
/// nothing yet (it is created); never a file, a device, a FIFO or a store.
pub fn check_folder(path: &Path) -> Result<(), IoError> {
    let real = resolve(path).map_err(os(path))?;
    match std::fs::metadata(&real) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(meta) => {
            let what = special(&meta)
                .or_else(|| sqlite_kind(&real))
                .unwrap_or("a file");
            Err(IoError::Refused {
                path: path.to_path_buf(),
                why: format!("it is {what}, not a folder; choose a folder path"),
            })
        }
        Err(_) => Ok(()),
    }
}

/// A file being written: a new temporary file beside its target, renamed
/// over the target by [`OutputFile::commit`], removed if dropped before.
pub struct OutputFile {
    shown: PathBuf,
    dest: PathBuf,
    tmp: PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
    done: bool,
}

impl OutputFile {
    /// Checks `path` ([`check_file`]) and opens the temporary file its
    /// content goes to.
    pub fn create(path: &Path) -> Result<OutputFile, IoError> {
        let dest = check_file(path)?;
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let dir = dest.parent().unwrap_or(Path::new("."));
        // The target's extension ends the temporary name too: a library
        // that writes by path picks its format by it (a PNG).
        let ext = dest
            .extension()
            .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
        let mut k = 0u32;
        loop {
            let tmp = dir.join(format!(".{name}.roost-tmp-{}-{k}{ext}", std::process::id()));
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
            {
                Ok(f) => {
                    return Ok(OutputFile {
                        shown: path.to_path_buf(),
                        dest,
                        tmp,
                        file: Some(std::io::BufWriter::new(f)),
                        done: false,
                    })
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && k < 100 => k += 1,
                Err(e) => return Err(os(path)(e)),
            }
        }
    }

    /// The temporary file, for a library that writes by path (a figure):
    /// write it there, then [`OutputFile::commit`].
    pub fn temp_path(&self) -> &Path {
        &self.tmp
    }

    /// For a library that writes by path: the temporary file is closed
    /// (and left empty) for the library to write at
    /// [`OutputFile::temp_path`].
    pub fn by_path(mut self) -> OutputFile {
        self.file.take();
        self
    }

    /// Where the file lands.
    pub fn target(&self) -> &Path {
        &self.dest
    }

    /// Flushes the content to disk and renames it over the target; returns
    /// the target. (With [`OutputFile::by_path`], whatever the library
    /// wrote at [`OutputFile::temp_path`].)
    pub fn commit(mut self) -> Result<PathBuf, IoError> {
        let e = os(&self.shown);
        if let Some(w) = self.file.take() {
            let f = w
                .into_inner()
                .map_err(|x| os(&self.shown)(x.into_error()))?;
            f.sync_all().map_err(os(&self.shown))?;
        } else {
            std::fs::File::open(&self.tmp)
                .and_then(|f| f.sync_all())
                .map_err(os(&self.shown))?;
        }
        std::fs::rename(&self.tmp, &self.dest).map_err(e)?;
        self.done = true;
        Ok(self.dest.clone())
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("the output file is written by path")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if !self.done {
            self.file.take();
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `path` through the guard: whole or not at all.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> Result<PathBuf, IoError> {
    let mut f = OutputFile::create(path)?;
    f.write_all(bytes.as_ref()).map_err(os(path))?;
    f.commit()
}

/// A CSV cell: quoted where it holds a comma, a quote or a line break; and
/// a text that a spreadsheet would run as a formula (it starts with `=`,
/// `+`, `-` or `@` and is not a number) gets a leading `'`, so that a name
/// such as `=HYPERLINK(…)` reads as text.
pub fn csv_cell(cell: &str) -> String {
    let risky = cell.starts_with(['=', '+', '-', '@']) && cell.trim().parse::<f64>().is_err();
    let cell = if risky {
        format!("'{cell}")
    } else {
        cell.to_string()
    };
    if cell.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", cell.replace('"', "\"\""))
    } else {
        cell
    }
}

/// Reads at most `limit` bytes of the file at `path`: a longer file (or a
/// device such as `/dev/zero` that never ends) is an error of kind
/// `InvalidData` saying so, instead of filling the memory.
pub fn read_bounded_bytes(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than {} MiB, more than any such file needs",
                limit.div_ceil(1 << 20)
            ),
        ));
    }
    Ok(bytes)
}

/// [`read_bounded_bytes`] of a UTF-8 text file.
pub fn read_bounded(path: &Path, limit: u64) -> std::io::Result<String> {
    String::from_utf8(read_bounded_bytes(path, limit)?)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8 text"))
}

/// An input text file of at most [`MAX_INPUT_BYTES`].
pub fn read_text(path: &Path) -> std::io::Result<String> {
    read_bounded(path, MAX_INPUT_BYTES)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("roost-io-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn refused(r: Result<PathBuf, IoError>) -> String {
        match r {
            Err(IoError::Refused { why, .. }) => why,
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn a_file_is_written_whole_through_a_temporary_file() {
        let d = scratch("whole");
        let target = d.join("out.csv");
        std::fs::write(&target, "old").unwrap();
        let mut f = OutputFile::create(&target).unwrap();
        f.write_all(b"new").unwrap();
        // Until the commit the target is as it was.
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        // A dropped file leaves the target and no temporary file.
        let mut g = OutputFile::create(&target).unwrap();
        g.write_all(b"half").unwrap();
        drop(g);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
    }

    #[test]
    fn stores_databases_folders_and_their_journals_are_refused() {
        let d = scratch("refused");
        let mut db = SQLITE_HEADER.to_vec();
        db.resize(100, 0);
        std::fs::write(d.join("other.db"), &db).unwrap();
        db[68..72].copy_from_slice(&0x526f_6f73u32.to_be_bytes());
        std::fs::write(d.join("s.sqlite"), &db).unwrap();
        std::fs::write(d.join("s.sqlite-wal"), b"").unwrap();
        std::os::unix::fs::symlink(d.join("s.sqlite"), d.join("link.csv")).unwrap();
        assert!(refused(check_file(&d.join("s.sqlite"))).contains("a roost results store"));
        assert!(refused(check_file(&d.join("other.db"))).contains("an SQLite database"));
        assert!(refused(check_file(&d.join("s.sqlite-wal"))).contains("-wal file of the database"));
        let via = refused(check_file(&d.join("link.csv")));
        assert!(
            via.contains("a roost results store") && via.contains("resolves to"),
            "{via}"
        );
        assert!(refused(check_file(&d)).contains("a folder"));
        assert!(check_folder(&d.join("s.sqlite")).is_err());
        check_folder(&d).unwrap();
        check_folder(&d.join("new")).unwrap();
        // The store is untouched by every attempt.
        assert_eq!(std::fs::read(d.join("s.sqlite")).unwrap(), db);
    }

    #[test]
    fn devices_and_fifos_are_refused_without_opening_them() {
        // /dev/null and /dev/full exist on every Linux machine.
        for dev in ["/dev/null", "/dev/full"] {
            assert!(
                refused(check_file(Path::new(dev))).contains("a device"),
                "{dev}"
            );
            assert!(write(Path::new(dev), b"x").is_err());
        }
        let d = scratch("fifo");
        let fifo = d.join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            // Opening a FIFO for reading would block here forever.
            assert!(refused(check_file(&fifo)).contains("a FIFO"));
        }
    }

    #[test]
    fn csv_cells_are_quoted_and_formulas_neutralised() {
        assert_eq!(csv_cell("plain"), "plain");
        assert_eq!(csv_cell("a,b"), "\"a,b\"");
        assert_eq!(csv_cell("=HYPERLINK(\"x\")"), "\"'=HYPERLINK(\"\"x\"\")\"");
        assert_eq!(csv_cell("@SUM(A1)"), "'@SUM(A1)");
        assert_eq!(csv_cell("-1.5"), "-1.5");
        assert_eq!(csv_cell("+2"), "+2");
        assert_eq!(csv_cell("-x"), "'-x");
    }

    #[test]
    fn reads_are_bounded() {
        let e = read_bounded(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("larger than 1 MiB"), "{e}");
        let d = scratch("read");
        std::fs::write(d.join("a.txt"), "hello").unwrap();
        assert_eq!(read_text(&d.join("a.txt")).unwrap(), "hello");
    }
}
