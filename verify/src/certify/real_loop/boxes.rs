//! What the box searches of a level share (docs/math/certificate.md §8, steps 4–5): the cube
//! of `y` around a ball, `V = |y|²` and `V̇ = 2 yᵀ ẏ` over a box, the Taylor-form enclosure,
//! and where the budget goes.

use crate::interval::{next_up, Interval};
use crate::jet::taylor;

use super::{RealLoopOptions, DIM, J5};

/// The root of a search of the ball `{|y|² ≤ c}`: the cube `[−√c, √c]⁵`, widened upwards so
/// that it surely covers the ball.
pub(super) fn cube(c: f64) -> [Interval; DIM] {
    let h = next_up(c.sqrt());
    [Interval::new(-h, h); DIM]
}

/// The volume of a box (the fraction of a root decided, for [`abandon`]).
pub(super) fn volume(b: &[Interval]) -> f64 {
    b.iter().map(|i| i.width()).product()
}

/// Whether a branch and bound that has evaluated `n` boxes and decided the fraction `done`
/// of its root's volume should be abandoned: after a tenth of `max_boxes`, when `n / done`
/// projects more than `max_boxes` (a heuristic that only ever gives up: the level is
/// then `unknown`, and the budget goes to the next level of the ladder).
pub(super) fn abandon(n: u64, done: f64, opts: &RealLoopOptions) -> Option<String> {
    if !opts.abandon || n < opts.max_boxes / 10 || n == 0 {
        return None;
    }
    let projected = n as f64 / done.max(1e-300);
    (projected > opts.max_boxes as f64).then(|| {
        format!(
            "abandoned after {n} boxes: {:.2}% of the volume decided, about {projected:.3e} boxes projected",
            100.0 * done
        )
    })
}

/// `V̇ = 2 yᵀ ẏ` as a jet in `y` over `yb`.
pub(super) fn vdot(yb: &[Interval; DIM], ydot: &[J5; DIM]) -> J5 {
    let mut a = J5::constant(Interval::ZERO);
    for i in 0..DIM {
        a = a.add(&J5::var(yb[i], i).mul(&ydot[i]));
    }
    a.scale(Interval::point(2.0))
}

/// `|y|² = V` over the box `yb`, each square's exact range, outward rounded.
pub(super) fn sum_sq(yb: &[Interval]) -> Interval {
    yb.iter().fold(Interval::ZERO, |a, y| a.add(y.sq()))
}

/// A function's range over the box `b` from its jets over it (`x`) and at its centre `cc`
/// (`c`): the Taylor forms where it is C² there (`jet::taylor`, §8 step 5), else `x`'s value.
pub(super) fn enclose(
    x: &J5,
    c: &J5,
    b: &[Interval; DIM],
    cc: &[f64; DIM],
    smooth: bool,
) -> Interval {
    if !smooth {
        return x.v;
    }
    taylor(x, c, b, cc)
}
