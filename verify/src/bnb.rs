//! Branch and bound over boxes: the two searches every check of [`crate::certify`] is made of.
//!
//! * [`prove`]: depth first, until every box of the domain is decided (the property holds on
//!   it), or one box gives a witness that it fails, or a limit is reached.
//! * [`Minimize`]: best first, for a certified lower bound of a minimum (or, negated, an upper
//!   bound of a maximum).
//!
//! A box is split in two at the middle of the coordinate, among those the property depends
//! on, that is widest relative to the domain.

use std::collections::BinaryHeap;
use std::time::Instant;

use crate::interval::Interval;

/// A box: one interval per coordinate.
pub type Boxn = Vec<Interval>;

/// The limits of one search.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// The most boxes it may evaluate.
    pub max_boxes: u64,
    /// When it must stop.
    pub deadline: Instant,
}

/// What a box evaluation decides.
pub enum Step<W> {
    /// The property holds on the whole box; the number is the box's margin.
    Done(f64),
    /// It fails, with this witness.
    Refuted(W),
    /// Undecided: split along one of these coordinates (a bit set).
    Split(u32),
}

/// How a [`prove`] ended.
#[derive(Debug)]
pub enum Proof<W> {
    /// Every box decided: the smallest margin.
    Proved(f64),
    /// A witness that the property fails.
    Refuted(W),
    /// A limit was reached, or a box could not be split further: why, and the box.
    Unknown(String, Boxn),
}

/// The relative width below which a coordinate is not split again.
const MIN_REL_WIDTH: f64 = 1e-12;

/// The coordinate of `mask` to split `b` along (the widest relative to `root_w`), if any is
/// still wide enough.
pub fn split_dim(b: &[Interval], root_w: &[f64], mask: u32) -> Option<usize> {
    let mut best = None;
    let mut best_w = MIN_REL_WIDTH;
    for (i, x) in b.iter().enumerate() {
        if i < 32 && mask & (1 << i) != 0 && root_w[i] > 0.0 {
            let w = x.width() / root_w[i];
            if w > best_w {
                best_w = w;
                best = Some(i);
            }
        }
    }
    best
}

/// `b` cut in two at the middle of coordinate `i`.
pub fn bisect(b: &[Interval], i: usize) -> (Boxn, Boxn) {
    let m = b[i].mid();
    let (mut l, mut r) = (b.to_vec(), b.to_vec());
    l[i] = Interval::new(b[i].lo, m);
    r[i] = Interval::new(m, b[i].hi);
    (l, r)
}

/// The middle of a box.
pub fn center(b: &[Interval]) -> Vec<f64> {
    b.iter().map(|x| x.mid()).collect()
}

/// Depth-first proof over `root`: `step` decides each box. Returns the outcome and the
/// number of boxes evaluated.
pub fn prove<W>(
    root: Boxn,
    limits: Limits,
    step: impl FnMut(&[Interval]) -> Step<W>,
) -> (Proof<W>, u64) {
    prove_until(root, limits, step, |_| None)
}

/// [`prove`], which also stops (unknown, with `give_up`'s reason) as soon as `give_up`, asked
/// with the number of boxes evaluated before each box, answers.
pub fn prove_until<W>(
    root: Boxn,
    limits: Limits,
    mut step: impl FnMut(&[Interval]) -> Step<W>,
    mut give_up: impl FnMut(u64) -> Option<String>,
) -> (Proof<W>, u64) {
    let root_w: Vec<f64> = root.iter().map(|x| x.width()).collect();
    let mut stack = vec![root];
    let mut boxes = 0u64;
    let mut margin = f64::INFINITY;
    while let Some(b) = stack.pop() {
        if boxes >= limits.max_boxes {
            return (
                Proof::Unknown(
                    format!("the limit of {} boxes was reached", limits.max_boxes),
                    b,
                ),
                boxes,
            );
        }
        if boxes.is_multiple_of(64) && Instant::now() > limits.deadline {
            return (
                Proof::Unknown("the time limit was reached".into(), b),
                boxes,
            );
        }
        if let Some(why) = give_up(boxes) {
            return (Proof::Unknown(why, b), boxes);
        }
        boxes += 1;
        match step(&b) {
            Step::Done(m) => margin = margin.min(m),
            Step::Refuted(w) => return (Proof::Refuted(w), boxes),
            Step::Split(mask) => match split_dim(&b, &root_w, mask) {
                Some(i) => {
                    let (l, r) = bisect(&b, i);
                    stack.push(r);
                    stack.push(l);
                }
                None => {
                    return (
                        Proof::Unknown("undecided on a box too small to split".into(), b),
                        boxes,
                    )
                }
            },
        }
    }
    (Proof::Proved(margin), boxes)
}

/// A box with a lower bound, ordered so that the heap pops the smallest bound first.
struct Item {
    lo: f64,
    b: Boxn,
    mask: u32,
}

impl PartialEq for Item {
    fn eq(&self, o: &Self) -> bool {
        self.lo.total_cmp(&o.lo).is_eq()
    }
}
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.lo.total_cmp(&self.lo)
    }
}

/// The result of a [`Minimize`] run.
#[derive(Clone, Debug)]
pub struct Minimum {
    /// A certified lower bound of the minimum over the roots.
    pub lower: f64,
    /// The smallest certified upper bound of a value attained (at [`Minimum::at`]).
    pub upper: f64,
    /// Where that value is attained.
    pub at: Vec<f64>,
    /// Boxes evaluated.
    pub boxes: u64,
    /// True if the gap closed to the tolerance; false if a limit stopped it.
    pub converged: bool,
}

/// Best-first minimisation: `eval(b)` returns a lower bound of `f` over `b` (`−∞` where `f`
/// is not certified defined on `b`: such a box is split like any other), an upper bound of
/// `f` at a point of `b` (`+∞` if none), that point, and the coordinates worth splitting.
/// Stops when `gap(lower, upper)` holds, or at a limit; `lower` is then certified.
pub fn minimize(
    roots: Vec<Boxn>,
    limits: Limits,
    gap: impl Fn(f64, f64) -> bool,
    mut eval: impl FnMut(&[Interval]) -> (f64, f64, Vec<f64>, u32),
) -> Minimum {
    let mut heap = BinaryHeap::new();
    let mut best = Minimum {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        at: Vec::new(),
        boxes: 0,
        converged: false,
    };
    // All roots have the same dimension; relative widths are taken against the widest root.
    let dim = roots.first().map_or(0, |r| r.len());
    let root_w: Vec<f64> = (0..dim)
        .map(|i| roots.iter().map(|r| r[i].width()).fold(0.0, f64::max))
        .collect();
    // A part's minimum is at least its whole's: a child's bound is raised to its parent's.
    let mut push = |b: Boxn, floor: f64, best: &mut Minimum, heap: &mut BinaryHeap<Item>| {
        best.boxes += 1;
        let (lo, up, at, mask) = eval(&b);
        if up < best.upper {
            best.upper = up;
            best.at = at;
        }
        heap.push(Item {
            lo: if lo.is_nan() {
                f64::NEG_INFINITY
            } else {
                lo.max(floor)
            },
            b,
            mask,
        });
    };
    for r in roots {
        push(r, f64::NEG_INFINITY, &mut best, &mut heap);
    }
    loop {
        let Some(top) = heap.pop() else {
            best.lower = best.upper;
            best.converged = true;
            return best;
        };
        if gap(top.lo, best.upper) {
            best.lower = top.lo;
            best.converged = true;
            return best;
        }
        // Two more boxes per split: stop before the limit would be passed.
        let stop = best.boxes + 2 > limits.max_boxes || Instant::now() > limits.deadline;
        let split = split_dim(&top.b, &root_w, top.mask);
        let (Some(i), false) = (split, stop) else {
            best.lower = top.lo;
            return best;
        };
        let (l, r) = bisect(&top.b, i);
        push(l, top.lo, &mut best, &mut heap);
        push(r, top.lo, &mut best, &mut heap);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_search_given_up_is_unknown_with_the_reason() {
        let limits = Limits {
            max_boxes: 1000,
            deadline: Instant::now() + std::time::Duration::from_secs(60),
        };
        // Never decided: split until given up at 10 boxes.
        let (p, n) = prove_until::<()>(
            vec![Interval::new(0.0, 1.0)],
            limits,
            |_| Step::Split(1),
            |n| (n >= 10).then(|| "enough".to_string()),
        );
        assert_eq!(n, 10);
        assert!(
            matches!(p, Proof::Unknown(ref why, _) if why == "enough"),
            "{p:?}"
        );
        // A search that is never given up proves what it proves.
        let (p, _) = prove_until::<()>(
            vec![Interval::new(0.0, 1.0)],
            limits,
            |b| {
                if b[0].width() < 0.3 {
                    Step::Done(1.0)
                } else {
                    Step::Split(1)
                }
            },
            |_| None,
        );
        assert!(matches!(p, Proof::Proved(m) if m == 1.0), "{p:?}");
    }
}
