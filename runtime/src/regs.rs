//! Register files: an image per parameter set, and per thread a few working copies.
//!
//! A law or a plant evaluates through `&self` and is `Send + Sync`, like a compiled law or a
//! hand-written plant, so it cannot own the registers it writes. Its *image* (the constants,
//! the parameters and the hoisted values, with a fresh id) is immutable; each thread keeps a
//! few register files, each tagged with the id of the image it was copied from. An
//! evaluation uses its thread's copy of its image: a copy is made when a thread first meets an
//! image (or meets it again after [`CACHED`] others), and that is the only time memory is
//! touched besides the registers themselves. A closed loop alternates a law and a plant on one
//! thread; both stay cached.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

/// How many register files a thread keeps.
const CACHED: usize = 4;

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// The persistent registers of one parameter set, with an id no other image has had.
/// Clones share the id: their values are equal, and an image never changes (a new parameter
/// set is a new image).
#[derive(Clone, Debug)]
pub(crate) struct Image {
    id: u64,
    values: Vec<f64>,
}

impl Image {
    pub(crate) fn new(values: Vec<f64>) -> Self {
        Image {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            values,
        }
    }

    /// The registers, to read a persistent value.
    pub(crate) fn values(&self) -> &[f64] {
        &self.values
    }

    /// Runs `f` on this thread's working copy of the image. `f` writes only input and
    /// temporary registers, which every tape writes before it reads them, so a copy stays
    /// equal to its image where it matters.
    #[inline]
    pub(crate) fn with<R>(&self, mut f: impl FnMut(&mut [f64]) -> R) -> R {
        let fast = FILES.try_with(|files| {
            files
                .try_borrow_mut()
                .ok()
                .map(|mut files| f(files.get(self)))
        });
        match fast {
            Ok(Some(r)) => r,
            // Only while the thread is being torn down, or if `f` re-entered (nothing here
            // does): a one-off copy rather than a panic.
            _ => f(&mut self.values.clone()),
        }
    }
}

thread_local! {
    static FILES: RefCell<Files> = const { RefCell::new(Files { ids: [0; CACHED], regs: Vec::new(), next: 0 }) };
}

/// A thread's register files: `regs[k]` is a copy of image `ids[k]` (0: none).
struct Files {
    ids: [u64; CACHED],
    regs: Vec<Vec<f64>>,
    next: usize,
}

impl Files {
    fn get(&mut self, image: &Image) -> &mut [f64] {
        let k = match self.ids.iter().position(|&id| id == image.id) {
            Some(k) if k < self.regs.len() => k,
            _ => {
                // A miss: the next file in turn gets a copy (allocating only when it is new
                // or smaller than the image).
                let k = self.next;
                self.next = (self.next + 1) % CACHED;
                while self.regs.len() <= k {
                    self.regs.push(Vec::new());
                }
                self.ids[k] = image.id;
                let r = &mut self.regs[k];
                r.clear();
                r.extend_from_slice(&image.values);
                k
            }
        };
        &mut self.regs[k]
    }
}
