//! The grid of initial conditions a basin map needs when none is given:
//! sized to the response of the cases it covers.

use crate::analysis::basin::IcGrid;
use crate::engine::batch::{Chain, Periods, Settings, collect};
use crate::engine::oscillator::Oscillator;
use crate::engine::record::Status;
use crate::lanes::Wide;
use crate::plan::range::Range;

/// The grid sized to the response of the cases `points` from `start`
/// (`None`: each case's rest state), `counts` points per axis.
///
/// # Method
/// Each case runs once from `start` with the reference periods
/// ([`Periods::Auto`]) and is traced densely (64 samples per period over
/// its period, or 8 periods when not periodic) from its final state, which
/// gives the extremes of x and x′ over its steady state; over all cases
/// `[x_lo, x_hi] × [v_lo, v_hi]`. The grid is that box widened by half its
/// size on every side, `x0 ∈ [x_lo − s_x/2, x_hi + s_x/2]` with
/// `s_x = max(x_hi − x_lo, 1)`, and x0′ alike. When no case ends `ok` it is
/// `[x_r − 4, x_r + 4] × [−4, 4]` around the first case's rest x_r.
pub fn response_grid<M: Oscillator>(
    model: &M,
    settings: &Settings,
    points: &[M::Params],
    start: Option<(f64, f64)>,
    counts: (usize, usize),
    threads: usize,
) -> IcGrid {
    let s = Settings {
        transient: Periods::Auto,
        record: Periods::Auto,
        ..settings.clone()
    };
    let chains: Vec<Chain<M::Params>> = (0u64..)
        .zip(points)
        .map(|(id, p)| Chain::single(id, p.clone(), start))
        .collect();
    let mut bx = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for r in collect::<Wide, M>(model, &s, &chains, threads) {
        if r.status != Status::Ok {
            continue;
        }
        let n = if r.period > 0 { r.period } else { 8 };
        let tr = crate::engine::trace::trace(model, &r.params, &s, (r.x_end, r.v_end), 0, n, 64);
        bx[0] = bx[0].min(r.x_min);
        bx[1] = bx[1].max(r.x_max);
        for q in &tr.points {
            bx[2] = bx[2].min(q.xd);
            bx[3] = bx[3].max(q.xd);
        }
    }
    let axis = |lo: f64, hi: f64, n: usize| {
        let s = (hi - lo).max(1.0);
        let (a, b) = (lo - 0.5 * s, hi + 0.5 * s);
        Range {
            start: a,
            stop: if n == 1 { a } else { b },
            count: n,
        }
    };
    if bx.iter().all(|v| v.is_finite()) {
        IcGrid {
            x0: axis(bx[0], bx[1], counts.0),
            v0: axis(bx[2], bx[3], counts.1),
        }
    } else {
        let xr = points.first().map_or(0.0, |p| model.rest(p).0);
        IcGrid {
            x0: axis(xr - 2.0, xr + 2.0, counts.0),
            v0: axis(-2.0, 2.0, counts.1),
        }
    }
}
