//! Zero allocations: a counting global allocator sees none over 1e5 calls of the generated
//! `iida_step` (f64 and f32). Only the test's own thread is counted: the harness's main
//! thread may allocate meanwhile (e.g. its "running for over 60 seconds" notice on a loaded
//! machine), and that is not the generated code's doing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Const-initialised, so reading it never allocates.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTED.with(Cell::get) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn iida_step_never_allocates() {
    let m64 = controller::model::f64::Model::new(&controller::model::f64::Params::DEFAULT);
    let m32 = controller::model::f32::Model::new(&controller::model::f32::Params::DEFAULT);
    let mut acc64 = 0.0f64;
    let mut acc32 = 0.0f32;
    COUNTED.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::SeqCst);
    for i in 0..100_000u32 {
        let t = f64::from(i) * 1e-5;
        let o = black_box(&m64).iida_step(
            black_box(0.1 - t),
            black_box(0.3 - t),
            0.01,
            -0.02,
            black_box(t),
        );
        acc64 += o.v + o.zeta_dot + o.u1 + o.H_d;
        let t = t as f32;
        let o = black_box(&m32).iida_step(
            black_box(0.1 - t),
            black_box(0.3 - t),
            0.01,
            -0.02,
            black_box(t),
        );
        acc32 += o.v + o.zeta_dot + o.u1 + o.H_d;
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert!(black_box(acc64).is_finite() && black_box(acc32).is_finite());
    assert_eq!(
        after - before,
        0,
        "allocations during 1e5 calls of iida_step"
    );
    // The counter does count.
    let v = black_box(vec![1u8; 16]);
    assert!(ALLOCS.load(Ordering::SeqCst) > after);
    drop(v);
    COUNTED.with(|c| c.set(false));
}
