//! How far a load has read its file, for progress bars.
//!
//! [`observe`] runs a load with an observer on the current thread; the readers of
//! the single-file formats (raw, NIfTI, NRRD, MetaImage, VTK ImageData, NanoVDB)
//! report `(bytes read, file size)` as they consume the file. They count the file's
//! bytes, not the decoded ones, so a gzip payload reports true progress through its
//! decompression too. Loads without an observer pay one thread-local lookup per
//! file. Folder formats (DICOM series, Zarr) report nothing.

use std::cell::RefCell;
use std::io::Read;
use std::path::Path;
use std::rc::Rc;

type Observer = Rc<dyn Fn(u64, u64)>;

thread_local! {
    static OBSERVER: RefCell<Option<Observer>> = const { RefCell::new(None) };
}

/// Bytes between two reports.
const REPORT_EVERY: u64 = 1 << 20;

/// Runs `load` with `report(read, total)` called as files are read on this thread.
pub fn observe<T>(report: impl Fn(u64, u64) + 'static, load: impl FnOnce() -> T) -> T {
    let previous = OBSERVER.with(|o| o.replace(Some(Rc::new(report))));
    let result = load();
    OBSERVER.with(|o| *o.borrow_mut() = previous);
    result
}

fn current() -> Option<Observer> {
    OBSERVER.with(|o| o.borrow().clone())
}

/// A reader that reports how much of a `total`-byte file it has read.
pub(crate) struct Counting<R> {
    inner: R,
    read: u64,
    reported: u64,
    total: u64,
    observer: Observer,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read += n as u64;
        let at_end = n == 0 || self.read >= self.total;
        if self.read > self.reported && (self.read - self.reported >= REPORT_EVERY || at_end) {
            self.reported = self.read;
            (self.observer)(self.read.min(self.total), self.total);
        }
        Ok(n)
    }
}

/// `reader` over a file of `total` bytes, counted if a load is observed.
pub(crate) fn counted<'a, R: Read + 'a>(reader: R, already: u64, total: u64) -> Box<dyn Read + 'a> {
    match current() {
        Some(observer) => Box::new(Counting {
            inner: reader,
            read: already,
            reported: already,
            total,
            observer,
        }),
        None => Box::new(reader),
    }
}

/// `std::fs::read`, reporting progress if a load is observed.
pub(crate) fn read_file(path: &Path) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let total = file.metadata()?.len();
    let mut bytes = Vec::with_capacity(total as usize);
    let mut reader = counted(file, 0, total);
    // Chunks of the report interval, so that reports come evenly.
    let mut chunk = vec![0u8; REPORT_EVERY as usize];
    loop {
        match reader.read(&mut chunk) {
            Ok(0) => return Ok(bytes),
            Ok(n) => bytes.extend_from_slice(&chunk[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn observed_reads_report_up_to_the_file_size() {
        let dir = std::env::temp_dir().join(format!("lumivox-progress-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bytes.bin");
        std::fs::write(&path, vec![7u8; 3 * REPORT_EVERY as usize + 5]).unwrap();
        let seen = Rc::new(Cell::new((0u64, 0u64, 0u32)));
        let s = Rc::clone(&seen);
        let bytes = observe(
            move |read, total| {
                let (_, _, n) = s.get();
                s.set((read, total, n + 1));
            },
            || read_file(&path).unwrap(),
        );
        let (read, total, reports) = seen.get();
        assert_eq!(bytes.len() as u64, total);
        assert_eq!(read, total, "the last report is the whole file");
        assert!(reports >= 3, "{reports} reports");
        // Outside `observe` nothing is reported.
        assert!(current().is_none());
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A gzipped NIfTI goes through the counted payload reader: the reports end at
    /// the compressed file's size.
    #[test]
    fn a_gzipped_nifti_reports_its_file_bytes() {
        let dir = std::env::temp_dir().join(format!("lumivox-progress-nii-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("ball.nii.gz");
        crate::write::save(&crate::synthetic::lobed_ball(48), &path).unwrap();
        let size = std::fs::metadata(&path).unwrap().len();
        let last = Rc::new(Cell::new((0u64, 0u64)));
        let l = Rc::clone(&last);
        let volume = observe(
            move |read, total| l.set((read, total)),
            || crate::load(&path),
        );
        assert_eq!(volume.unwrap().dims(), [48, 48, 48]);
        assert_eq!(last.get(), (size, size));
        std::fs::remove_dir_all(&dir).ok();
    }
}
