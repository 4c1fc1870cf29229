//! Zero allocations: a counting global allocator sees none over 1e5 controller steps of
//! every system's generated law (f64 and f32, through `IIdaPbc::step`). Only the test's own
//! thread is counted, by a thread-local counter: the harness's main thread and the other
//! systems' tests may allocate meanwhile (e.g. the "running for over 60 seconds" notice on a
//! loaded machine), and that is not the generated code's doing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

struct Counting;

thread_local! {
    // Const-initialised, so reading them never allocates.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if COUNTED.with(Cell::get) {
        ALLOCS.with(|a| a.set(a.get() + 1));
    }
}

fn allocs() -> usize {
    ALLOCS.with(Cell::get)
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

/// 1e5 steps of the f64 and f32 controllers of a model, counting the allocations.
fn count_steps<M64, M32>() -> usize
where
    M64: controller::Law<T = f64, State = [f64; 4]>,
    M32: controller::Law<T = f32, State = [f32; 4]>,
{
    let cfg64 = controller::Config {
        v_max: Some(12.0),
        dead_zone: None,
    };
    let cfg32 = controller::Config {
        v_max: Some(12.0f32),
        dead_zone: None,
    };
    let mut c64 = controller::IIdaPbc::<M64>::new(&M64::default_params(), cfg64).unwrap();
    let mut c32 = controller::IIdaPbc::<M32>::new(&M32::default_params(), cfg32).unwrap();
    let (mut acc64, mut acc32) = (0.0f64, 0.0f32);
    COUNTED.with(|c| c.set(true));
    let before = allocs();
    for i in 0..100_000u32 {
        let t = f64::from(i) * 1e-5;
        let s = [0.1 - t, 0.3 - t, 0.01, -0.02];
        if let Ok(o) = black_box(&mut c64).step(black_box(&s), 1e-3) {
            acc64 += o.v + o.u1 + o.h_d;
        }
        if let Ok(o) = black_box(&mut c32).step(black_box(&s.map(|v| v as f32)), 1e-3) {
            acc32 += o.v + o.u1 + o.h_d;
        }
    }
    let after = allocs();
    assert!(black_box(acc64).is_finite() && black_box(acc32).is_finite());
    // The counter does count.
    let v = black_box(vec![1u8; 16]);
    assert!(allocs() > after);
    drop(v);
    COUNTED.with(|c| c.set(false));
    after - before
}

macro_rules! per_system {
    ($($name:ident),*) => {$(
        #[test]
        fn $name() {
            use controller::systems::$name::{f32, f64};
            let n = count_steps::<f64::Model, f32::Model>();
            assert_eq!(n, 0, "allocations during 1e5 steps of the {} law", stringify!($name));
        }
    )*};
}

controller::with_systems!(per_system);
