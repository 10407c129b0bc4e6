//! Dense samples of a traced lane ([`crate::engine::trace`]): which phases
//! of which periods, and the rows they make.
//!
//! Phase j/n of a period is τ = jT/n in its first half (2j < n) and
//! τ = −(n − j)T/n in its second, so phase ½ is the state just after the
//! wrap to −T/2. Phase 0 is the lane's own landing on τ = 0 (the strobe
//! sample), phase ½ its landing on T/2 after the wrap; the others are side
//! steps inside the lane's steps.

/// One sample of a trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// Time since the start of the traced window.
    pub t: f64,
    /// Period of the window the sample is in, from 0 (the window's end
    /// point is phase 0 of period `periods`).
    pub period: u32,
    /// Fraction of the period, in [0, 1).
    pub phase: f64,
    /// In-period time τ ∈ [−T/2, T/2) of the sample.
    pub tau: f64,
    /// Observed displacement x and x′.
    pub x: f64,
    pub xd: f64,
}

/// The samples of one lane: `n` a period in the periods `from..to` counted
/// from the case's start, plus phase 0 of period `to` (the window's end).
#[derive(Clone, Debug)]
pub(crate) struct Sampler {
    from: u32,
    to: u32,
    n: u32,
    t_per: f64,
    /// Phase index of the next side sample.
    j: u32,
    pub(crate) points: Vec<TracePoint>,
}

impl Sampler {
    pub(crate) fn new(from: u32, to: u32, n: u32, t_per: f64) -> Self {
        let n = n.max(1);
        Sampler {
            from,
            to,
            n,
            t_per,
            j: 0,
            points: Vec::with_capacity((to - from) as usize * n as usize + 1),
        }
    }

    fn tau_of(&self, j: u32) -> f64 {
        let n = self.n as f64;
        if 2 * j < self.n {
            j as f64 * self.t_per / n
        } else {
            -((self.n - j) as f64) * self.t_per / n
        }
    }

    fn push(&mut self, period: u32, j: u32, x: f64, xd: f64) {
        let w = period - self.from;
        let phase = j as f64 / self.n as f64;
        self.points.push(TracePoint {
            t: (w as f64 + phase) * self.t_per,
            period: w,
            phase,
            tau: if j == 0 { 0.0 } else { self.tau_of(j) },
            x,
            xd,
        });
    }

    /// τ of side sample `j`, if it is in the same half as `j − 1` (or `j`
    /// starts a half).
    fn next_in_half(&self, j: u32, first_half: bool) -> f64 {
        let ok = if first_half {
            2 * j < self.n
        } else {
            j < self.n
        };
        if ok { self.tau_of(j) } else { f64::INFINITY }
    }

    /// At τ = 0 as period `period` starts, observed (x, x′): the phase-0
    /// row (or the window's end point). Returns τ of the first side sample.
    pub(crate) fn period_start(&mut self, period: u32, x: f64, xd: f64) -> f64 {
        if period < self.from || period > self.to {
            return f64::INFINITY;
        }
        self.push(period, 0, x, xd);
        if period == self.to {
            // The end point is phase 0 of the period after the window.
            return f64::INFINITY;
        }
        self.j = 1;
        self.next_in_half(1, true)
    }

    /// Just after the wrap to −T/2 in period `period`, observed (x, x′):
    /// the phase-½ row for even `n`. Returns τ of the next side sample.
    pub(crate) fn wrapped(&mut self, period: u32, x: f64, xd: f64) -> f64 {
        if period < self.from || period >= self.to {
            return f64::INFINITY;
        }
        self.j = self.n.div_ceil(2);
        if 2 * self.j == self.n {
            self.push(period, self.j, x, xd);
            self.j += 1;
        }
        self.next_in_half(self.j, false)
    }

    /// The side sample at the τ last returned, observed (x, x′). Returns τ
    /// of the next one in the same half.
    pub(crate) fn sampled(&mut self, period: u32, x: f64, xd: f64) -> f64 {
        let first_half = 2 * self.j < self.n;
        self.push(period, self.j, x, xd);
        self.j += 1;
        self.next_in_half(self.j, first_half)
    }
}
