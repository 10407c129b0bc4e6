//! Periodic orbits continued in a parameter: pseudo-arclength continuation
//! of the fixed points of the n-th stroboscopic map by multiple shooting
//! ([`crate::analysis::shooting`]), with their Floquet multipliers
//! ([`crate::analysis::floquet`]), and the folds, period doublings and
//! grazings found and refined along each branch.
//!
//! Many branches advance side by side: every round, each branch asks for
//! the one-period segments its current Newton iterate needs, all of them
//! are integrated together in the engine's lane batches, and each branch
//! takes its own results. A branch's points depend only on its own
//! segments, never on the branches beside it.

use std::fmt;

use crate::analysis::floquet::{Mat2, apply, doubling_direction, monodromy};
use crate::analysis::shooting::{
    Linearization, OrbitStats, SegmentEnd, Shooter, orbit_stats, parameter_column,
};
use crate::engine::record::Regime;
use crate::error::Result;
use crate::models::{Model, Named};

/// What happens to a periodic orbit at a [`Bifurcation`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum BifurcationKind {
    /// A turning point: the branch folds back in the parameter, a real
    /// multiplier passes through +1, stable and unstable orbits meet.
    Fold,
    /// A real multiplier passes through −1: the period-2n orbit is born.
    PeriodDoubling,
    /// The orbit's x_min or x_max reaches a backlash edge ±1.
    Grazing,
}

impl BifurcationKind {
    /// The name used in tables and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            BifurcationKind::Fold => "fold",
            BifurcationKind::PeriodDoubling => "period_doubling",
            BifurcationKind::Grazing => "grazing",
        }
    }
}

impl fmt::Display for BifurcationKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

pub use crate::analysis::floquet::Multiplier;

/// One converged periodic orbit on a branch.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchPoint<P> {
    /// The branch it lies on.
    pub branch: u32,
    /// Position along the branch, 0 at the branch's first point, in
    /// arclength order.
    pub index: u32,
    /// Signed pseudo-arclength from the branch's seed.
    pub arclength: f64,
    /// Every parameter, the continuation parameter at this point.
    pub params: P,
    /// Forcing periods of the orbit (shooting segments).
    pub period: u32,
    /// Both multipliers inside the unit circle.
    pub stable: bool,
    /// The multipliers, largest modulus first.
    pub multipliers: [Multiplier; 2],
    /// |det M − exp(∫₀^{nT} ∂y″/∂y′ dt)| / exp(…): zero up to integration
    /// error (the Lyapunov-sum identity).
    pub det_residual: f64,
    /// Newton iterations the corrector took.
    pub newton_iterations: u32,
    /// x_rms over the orbit.
    pub x_rms: f64,
    pub x_min: f64,
    pub x_max: f64,
    /// Contact regime of the orbit.
    pub regime: Regime,
    /// The strobe state (x, x′) at τ = 0 of the orbit's first period.
    pub u0: (f64, f64),
}

/// A bifurcation found along a branch, refined in the parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Bifurcation<P> {
    /// The branch it lies on.
    pub branch: u32,
    pub kind: BifurcationKind,
    /// Every parameter at the refined point.
    pub params: P,
    /// Forcing periods of the orbit.
    pub period: u32,
    /// x_rms, x_min, x_max of the orbit there.
    pub x_rms: f64,
    pub x_min: f64,
    pub x_max: f64,
    /// The multipliers there, largest modulus first.
    pub multipliers: [Multiplier; 2],
    /// The strobe state (x, x′) at τ = 0.
    pub u0: (f64, f64),
    /// Signed arclength along its branch.
    pub arclength: f64,
    /// Grazing: the edge reached (−1 or +1); NaN otherwise.
    pub edge: f64,
    /// Period doubling: the period-2n branch switched onto, if any.
    pub child: Option<u32>,
}

/// How branches are continued.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// The continuation parameter, by name.
    pub param: String,
    /// The parameter range; a branch stops where it leaves it.
    pub lo: f64,
    pub hi: f64,
    /// First, smallest and largest pseudo-arclength step.
    pub ds: f64,
    pub ds_min: f64,
    pub ds_max: f64,
    /// Points per direction of a branch at most.
    pub max_points: usize,
    /// The longest orbit followed, in forcing periods: seeds taken from a
    /// scan skip longer orbits, and a period doubling switches onto the
    /// period-2n branch while 2n is at most this (1: no switching).
    pub max_period: u32,
    /// Branches at most, children of period doublings included.
    pub max_branches: usize,
    /// Integration tolerance (relative and absolute) of the segments.
    pub tol: f64,
    /// Newton stops when its step is below this, each unknown relative to
    /// 1 + its size (or when the steps stop shrinking below 1e-8).
    pub newton_tol: f64,
    /// Newton iterations per point at most.
    pub max_newton: u32,
    /// Bifurcations are refined to this width in the parameter.
    pub refine_tol: f64,
    /// Threads (0: all cores).
    pub threads: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            param: "omega".into(),
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
            ds: 0.01,
            ds_min: 1e-7,
            ds_max: 0.05,
            max_points: 2000,
            max_period: 8,
            max_branches: 64,
            tol: 1e-11,
            newton_tol: 1e-11,
            max_newton: 10,
            refine_tol: 1e-9,
            threads: 0,
        }
    }
}

/// Where a branch starts: parameters at the seed and a guess of the
/// orbit's n strobe states u₀ … u_{n−1}.
#[derive(Clone, Debug, PartialEq)]
pub struct Seed<P> {
    pub params: P,
    pub orbit: Vec<(f64, f64)>,
}

/// One continued branch, for the report.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchSummary {
    pub branch: u32,
    /// The seed (its index among the seeds) the branch grew from.
    pub seed: usize,
    /// The branch it was switched from at a period doubling.
    pub parent: Option<u32>,
    pub period: u32,
    pub points: usize,
    /// Why each end stopped (the backward end first; one entry for a
    /// branch continued in one direction).
    pub ends: Vec<&'static str>,
}

/// Everything continued from a set of seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct Continued<P> {
    /// Every branch's points, by branch, in arclength order.
    pub points: Vec<BranchPoint<P>>,
    /// Every bifurcation, by branch, in arclength order.
    pub bifurcations: Vec<Bifurcation<P>>,
    pub branches: Vec<BranchSummary>,
    /// Seeds whose Newton did not converge (their index).
    pub failed_seeds: Vec<usize>,
    /// Points where det M ≥ 1 made a Neimark–Sacker bifurcation possible:
    /// none for a damped model.
    pub undamped_points: usize,
}

impl<P: Clone> Continued<P> {
    /// Nothing continued yet.
    pub fn empty() -> Self {
        Continued {
            points: Vec::new(),
            bifurcations: Vec::new(),
            branches: Vec::new(),
            failed_seeds: Vec::new(),
            undamped_points: 0,
        }
    }

    /// What grew from seed `seed` alone, as if it had been the only seed
    /// (seed 0): its branches renumbered from 0 in the order of their ids.
    /// A seed's branches never depend on the seeds beside it, so this is
    /// what continuing it alone gives.
    pub fn of_seed(&self, seed: usize) -> Continued<P> {
        let ids: Vec<u32> = self
            .branches
            .iter()
            .filter(|b| b.seed == seed)
            .map(|b| b.branch)
            .collect();
        let new = |id: u32| ids.iter().position(|&x| x == id).map(|i| i as u32);
        let mut out = Continued::empty();
        out.failed_seeds = if self.failed_seeds.contains(&seed) {
            vec![0]
        } else {
            Vec::new()
        };
        for p in &self.points {
            if let Some(b) = new(p.branch) {
                // det M = μ₁μ₂ (the imaginary parts cancel for a pair).
                let [m1, m2] = p.multipliers;
                if m1.0 * m2.0 - m1.1 * m2.1 >= 1.0 {
                    out.undamped_points += 1;
                }
                out.points.push(BranchPoint {
                    branch: b,
                    ..p.clone()
                });
            }
        }
        for f in &self.bifurcations {
            if let Some(b) = new(f.branch) {
                out.bifurcations.push(Bifurcation {
                    branch: b,
                    child: f.child.and_then(new),
                    ..f.clone()
                });
            }
        }
        for s in &self.branches {
            if let Some(b) = new(s.branch) {
                out.branches.push(BranchSummary {
                    branch: b,
                    seed: 0,
                    parent: s.parent.and_then(new),
                    ..s.clone()
                });
            }
        }
        out
    }

    /// Append `other`, its branch ids shifted past this one's and its seed
    /// indices by `seeds`, the number of seeds behind this one.
    pub fn append(&mut self, mut other: Continued<P>, seeds: usize) {
        let next = self
            .branches
            .iter()
            .map(|b| b.branch + 1)
            .max()
            .unwrap_or(0);
        other.renumber(next);
        other.branches.iter_mut().for_each(|b| b.seed += seeds);
        self.failed_seeds
            .extend(other.failed_seeds.iter().map(|i| i + seeds));
        self.undamped_points += other.undamped_points;
        self.points.extend(other.points);
        self.bifurcations.extend(other.bifurcations);
        self.branches.extend(other.branches);
    }
}

impl<P> Continued<P> {
    /// Shift every branch id (and every reference to one) by `offset`.
    pub fn renumber(&mut self, offset: u32) {
        for p in &mut self.points {
            p.branch += offset;
        }
        for b in &mut self.bifurcations {
            b.branch += offset;
            b.child = b.child.map(|x| x + offset);
        }
        for b in &mut self.branches {
            b.branch += offset;
            b.parent = b.parent.map(|x| x + offset);
        }
    }
}

/// A converged orbit on a branch.
#[derive(Clone, Debug)]
struct Sol {
    z: Vec<f64>,
    segs: Vec<SegmentEnd>,
    stats: OrbitStats,
    iters: u32,
    /// Unit tangent (weighted norm), pointing the run's way.
    t: Vec<f64>,
    /// Signed arclength from the seed.
    s: f64,
}

impl Sol {
    fn lambda(&self) -> f64 {
        self.z[self.z.len() - 1]
    }

    fn u0(&self) -> (f64, f64) {
        (self.z[0], self.z[1])
    }
}

/// The test functions whose sign changes mark bifurcations.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Test {
    Fold,
    Doubling,
    /// x_min (false) or x_max (true) minus the edge.
    Graze {
        max: bool,
        edge: f64,
    },
}

impl Test {
    const ALL: [Test; 6] = [
        Test::Fold,
        Test::Doubling,
        Test::Graze {
            max: false,
            edge: -1.0,
        },
        Test::Graze {
            max: false,
            edge: 1.0,
        },
        Test::Graze {
            max: true,
            edge: -1.0,
        },
        Test::Graze {
            max: true,
            edge: 1.0,
        },
    ];

    fn value(self, s: &Sol) -> f64 {
        match self {
            Test::Fold => s.t[s.t.len() - 1],
            Test::Doubling => s.stats.floquet.doubling_test(),
            Test::Graze { max, edge } => (if max { s.stats.x_max } else { s.stats.x_min }) - edge,
        }
    }

    fn kind(self) -> BifurcationKind {
        match self {
            Test::Fold => BifurcationKind::Fold,
            Test::Doubling => BifurcationKind::PeriodDoubling,
            Test::Graze { .. } => BifurcationKind::Grazing,
        }
    }
}

/// A bracketed sign change being narrowed by regula falsi (Illinois) in
/// the arclength from point `a` along its tangent.
#[derive(Clone, Debug)]
struct Refine {
    test: Test,
    a: Sol,
    lo: (f64, f64, Sol),
    hi: (f64, f64, Sol),
    /// Which end was kept last (−1 lo, +1 hi), for Illinois' halving.
    kept: i8,
    iters: u32,
}

#[derive(Clone, Debug)]
enum Task {
    /// Newton at the seed's parameter value.
    Seed,
    /// A pseudo-arclength step of `sigma` from the last point.
    Step { sigma: f64 },
    /// A trial point of a refinement at arclength `sigma` from its `a`.
    Refine { r: Box<Refine>, sigma: f64 },
    /// The branch's last point, on the range's end `bound`.
    Boundary,
    /// Onto the period-2n branch at a period doubling `at` (its orbit
    /// doubled), along the doubled eigenvector `t`.
    Switch {
        at: Box<Sol>,
        t: Vec<f64>,
        sigma: f64,
        tries: u32,
    },
}

/// A Newton iteration in progress.
#[derive(Clone, Debug)]
struct Newton {
    z: Vec<f64>,
    /// The border row and its right-hand side: c·z = r.
    c: Vec<f64>,
    r: f64,
    /// The border of the tangent solve.
    ct: Vec<f64>,
    /// Where the predictor put z (for the distance guard).
    start: Vec<f64>,
    iters: u32,
    /// The last step's relative size.
    last: f64,
    /// ∂P/∂λ from the first iteration, kept for the later ones (a chord
    /// in the parameter column: half the segments per iteration).
    dp: Option<Vec<(f64, f64)>>,
}

impl Newton {
    /// Newton from `z` on G = 0 and the border c·z = r, the tangent's
    /// border `ct`.
    fn new(z: Vec<f64>, c: Vec<f64>, r: f64, ct: Vec<f64>) -> Self {
        Newton {
            start: z.clone(),
            z,
            c,
            r,
            ct,
            iters: 0,
            last: f64::INFINITY,
            dp: None,
        }
    }

    /// Newton from `z` at the parameter value `at` (the border e_λ).
    fn natural(z: Vec<f64>, at: f64, ct: Option<Vec<f64>>) -> Self {
        let mut e = vec![0.0; z.len()];
        e[z.len() - 1] = 1.0;
        Newton::new(z, e.clone(), at, ct.unwrap_or(e))
    }
}

/// Why a seed's run ends without a point when its Newton fails.
const SEED_FAILED: &str = "seed did not converge";

/// One direction of one branch.
struct Run<P> {
    branch: u32,
    /// The seed (its index) the run grew from.
    seed: usize,
    parent: Option<u32>,
    backward: bool,
    n: usize,
    base: P,
    points: Vec<Sol>,
    bifs: Vec<(Test, Sol)>,
    /// For a period-2n branch: the parameter value of the period doubling
    /// it was switched onto at.
    born_at: Option<f64>,
    ds: f64,
    task: Option<Task>,
    newton: Option<Newton>,
    queue: std::collections::VecDeque<Refine>,
    end: Option<&'static str>,
}

/// Something a run asks the driver to start.
enum Spawn<P> {
    /// The seed's other direction.
    Backward(Run<P>),
    /// A period-2n branch from a period doubling.
    Child {
        parent: u32,
        at: Sol,
        t: Vec<f64>,
        base: P,
    },
}

/// ⟨a, b⟩ with the state part weighted 1/n, so that the arclength means
/// the same for every period.
fn dot(a: &[f64], b: &[f64], n: usize) -> f64 {
    let m = a.len() - 1;
    let w = 1.0 / n as f64;
    let s: f64 = a[..m].iter().zip(&b[..m]).map(|(x, y)| x * y).sum();
    w * s + a[m] * b[m]
}

fn weighted(t: &[f64], n: usize) -> Vec<f64> {
    let m = t.len() - 1;
    let w = 1.0 / n as f64;
    t.iter()
        .enumerate()
        .map(|(i, v)| if i < m { w * v } else { *v })
        .collect()
}

fn normalized(mut t: Vec<f64>, n: usize) -> Vec<f64> {
    let norm = dot(&t, &t, n).sqrt();
    t.iter_mut().for_each(|v| *v /= norm);
    t
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

impl<P: Named> Run<P> {
    /// A run of branch `branch` with period-`n` orbits and nothing to do yet.
    fn new(branch: u32, seed: usize, base: P, n: usize, ds: f64) -> Self {
        Run {
            branch,
            seed,
            parent: None,
            backward: false,
            n,
            base,
            points: Vec::new(),
            bifs: Vec::new(),
            born_at: None,
            ds,
            task: None,
            newton: None,
            queue: Default::default(),
            end: None,
        }
    }

    /// Set up Newton for a point at arclength `sigma` from `a` along `t`.
    fn predict(&mut self, a_z: &[f64], t: &[f64], sigma: f64) {
        let z: Vec<f64> = a_z.iter().zip(t).map(|(z, t)| z + sigma * t).collect();
        let c = weighted(t, self.n);
        let r = c.iter().zip(&z).map(|(c, z)| c * z).sum();
        self.newton = Some(Newton::new(z, c.clone(), r, c));
    }

    fn last(&self) -> &Sol {
        self.points.last().expect("a stepping run has a point")
    }

    /// The segments the current Newton iterate needs: every u_k at λ, and
    /// on the first iteration at λ + h too (for ∂P/∂λ).
    fn requests<M: Model<Params = P>>(&self, sh: &Shooter<M>) -> Result<Vec<(P, (f64, f64))>> {
        let nw = self
            .newton
            .as_ref()
            .expect("an active run has a Newton iterate");
        let l = nw.z[nw.z.len() - 1];
        let p = sh.at(&self.base, l)?;
        let us = (0..self.n).map(|k| (nw.z[2 * k], nw.z[2 * k + 1]));
        let mut r: Vec<_> = us.clone().map(|u| (p.clone(), u)).collect();
        if nw.dp.is_none() {
            let q = sh.at(&self.base, l + fd_step(l))?;
            r.extend(us.map(|u| (q.clone(), u)));
        }
        Ok(r)
    }

    /// Take the segments of the current iterate; returns what to start.
    fn feed(&mut self, segs: &[SegmentEnd], o: &Options) -> Vec<Spawn<P>> {
        let nw = self.newton.as_mut().expect("fed runs have an iterate");
        nw.iters += 1;
        let ok = segs.iter().all(|s| s.ok);
        let base = &segs[..self.n];
        if segs.len() == 2 * self.n {
            let l = nw.z[nw.z.len() - 1];
            nw.dp = Some(parameter_column(base, &segs[self.n..], fd_step(l)));
        }
        let dp = nw.dp.as_ref().expect("set on the first iteration");
        let lin = Linearization { base, dp };
        let step = if ok {
            lin.step(&nw.z, &nw.c, nw.r)
        } else {
            vec![f64::NAN]
        };
        if !step.iter().all(|v| v.is_finite()) {
            return self.failed(o);
        }
        // The step relative to each unknown's size; converged below the
        // tolerance, or once the steps stop shrinking below 1e-8 (the
        // integration's noise floor of a strongly unstable orbit).
        let r = step
            .iter()
            .zip(&nw.z)
            .fold(0.0f64, |m, (d, z)| m.max(d.abs() / (1.0 + z.abs())));
        let stalled = r < 1e-8 && r > 0.25 * nw.last;
        nw.last = r;
        if r < o.newton_tol || stalled {
            let t = lin.tangent(&nw.ct);
            let sol = Sol {
                z: nw.z.clone(),
                segs: base.to_vec(),
                stats: orbit_stats(base),
                iters: nw.iters,
                t: normalized(t, self.n),
                s: 0.0,
            };
            return self.converged(sol, o);
        }
        nw.z.iter_mut().zip(&step).for_each(|(z, d)| *z += d);
        // A corrector that wanders far from its predictor is heading for
        // another branch.
        let away: Vec<f64> = nw.z.iter().zip(&nw.start).map(|(a, b)| a - b).collect();
        let guard = match self.task {
            Some(Task::Seed) => f64::INFINITY,
            _ => 2.0 * self.ds.max(o.ds_min) + 1e-3,
        };
        if nw.iters >= o.max_newton || dot(&away, &away, self.n).sqrt() > guard {
            return self.failed(o);
        }
        Vec::new()
    }

    fn failed(&mut self, o: &Options) -> Vec<Spawn<P>> {
        match self.task.take() {
            Some(Task::Seed) => self.stop(SEED_FAILED),
            Some(Task::Step { sigma }) => {
                self.ds = 0.5 * sigma;
                if self.ds < o.ds_min {
                    self.stop("step collapsed");
                } else {
                    self.next_step();
                }
            }
            Some(Task::Refine { r, .. }) => {
                // Keep the better end of the bracket, unrefined.
                let best = if r.lo.1.abs() <= r.hi.1.abs() {
                    r.lo.2
                } else {
                    r.hi.2
                };
                return self.refined(r.test, best, o);
            }
            Some(Task::Switch {
                at,
                t,
                sigma,
                tries,
            }) => return self.switch_again(*at, t, sigma, tries),
            Some(Task::Boundary) => self.stop("left the range"),
            None => self.stop("no task"),
        }
        Vec::new()
    }

    fn stop(&mut self, why: &'static str) {
        self.end = Some(why);
        self.task = None;
        self.newton = None;
    }

    fn next_step(&mut self) {
        if let Some(r) = self.queue.pop_front() {
            let sigma = falsi(&r);
            let (z, t) = (r.a.z.clone(), r.a.t.clone());
            self.task = Some(Task::Refine {
                r: Box::new(r),
                sigma,
            });
            self.predict(&z, &t, sigma);
            return;
        }
        let (z, t) = (self.last().z.clone(), self.last().t.clone());
        let sigma = self.ds;
        self.task = Some(Task::Step { sigma });
        self.predict(&z, &t, sigma);
    }

    fn converged(&mut self, mut sol: Sol, o: &Options) -> Vec<Spawn<P>> {
        let task = self.task.take().expect("a converging run has a task");
        match task {
            Task::Seed => {
                if halved(&sol.z, self.n) {
                    // A shorter orbit taken twice (a sweep case read as
                    // period 2n near a period doubling): not a new branch.
                    self.stop("the seed's orbit has a shorter period");
                    return Vec::new();
                }
                if sol.t[sol.t.len() - 1] < 0.0 {
                    sol.t.iter_mut().for_each(|v| *v = -*v);
                }
                let mut back = Run::new(self.branch, self.seed, self.base.clone(), self.n, self.ds);
                back.backward = true;
                let mut bs = sol.clone();
                bs.t.iter_mut().for_each(|v| *v = -*v);
                back.points.push(bs);
                back.next_step();
                self.points.push(sol);
                self.next_step();
                vec![Spawn::Backward(back)]
            }
            Task::Step { sigma } => {
                let prev = self.last().clone();
                orient(&mut sol, &prev.t, self.n);
                let cos = dot(&sol.t, &prev.t, self.n);
                if cos < 0.9 {
                    // Too sharp a turn for one step: the predictor may
                    // have jumped onto another branch.
                    self.task = Some(Task::Step { sigma });
                    return self.failed(o);
                }
                sol.s = prev.s + if self.backward { -sigma } else { sigma };
                let l = sol.lambda();
                if !(o.lo..=o.hi).contains(&l) {
                    // Land on the range's end, by Newton at the bound from
                    // the chord's point there.
                    let bound = if l > o.hi { o.hi } else { o.lo };
                    let theta = (bound - prev.lambda()) / (l - prev.lambda());
                    let z: Vec<f64> = prev
                        .z
                        .iter()
                        .zip(&sol.z)
                        .map(|(a, b)| a + theta * (b - a))
                        .collect();
                    self.task = Some(Task::Boundary);
                    self.newton = Some(Newton::natural(z, bound, Some(weighted(&prev.t, self.n))));
                    return Vec::new();
                }
                self.queue_events(&prev, &sol, sigma);
                self.ds = if sol.iters <= 3 {
                    (1.5 * sigma).min(o.ds_max)
                } else if sol.iters >= 6 {
                    (0.6 * sigma).max(o.ds_min)
                } else {
                    sigma
                };
                let closed = self.points.len() > 3 && {
                    let first = &self.points[0];
                    let d: Vec<f64> = sol.z.iter().zip(&first.z).map(|(a, b)| a - b).collect();
                    dot(&d, &d, self.n).sqrt() < 0.5 * sigma
                };
                self.points.push(sol);
                if closed {
                    self.end = Some("closed on itself");
                } else if self.points.len() >= o.max_points {
                    self.end = Some("point limit");
                }
                self.advance();
                Vec::new()
            }
            Task::Refine { mut r, sigma } => {
                orient(&mut sol, &r.a.t, self.n);
                sol.s = r.a.s + if self.backward { -sigma } else { sigma };
                let f = r.test.value(&sol);
                r.iters += 1;
                if f.signum() == r.lo.1.signum() {
                    r.lo = (sigma, f, sol);
                    if r.kept == -1 {
                        r.hi.1 *= 0.5;
                    }
                    r.kept = -1;
                } else {
                    r.hi = (sigma, f, sol);
                    if r.kept == 1 {
                        r.lo.1 *= 0.5;
                    }
                    r.kept = 1;
                }
                let width = (r.hi.2.lambda() - r.lo.2.lambda()).abs();
                let span = (r.hi.0 - r.lo.0).abs();
                if (width < o.refine_tol && span < 1e-4) || r.iters >= 40 || span < 1e-12 {
                    let best = if r.lo.1.abs() <= r.hi.1.abs() {
                        r.lo.2
                    } else {
                        r.hi.2
                    };
                    return self.refined(r.test, best, o);
                }
                let next = falsi(&r);
                let (z, t) = (r.a.z.clone(), r.a.t.clone());
                self.task = Some(Task::Refine { r, sigma: next });
                self.predict(&z, &t, next);
                Vec::new()
            }
            Task::Boundary => {
                let prev = self.last().clone();
                orient(&mut sol, &prev.t, self.n);
                let d: Vec<f64> = sol.z.iter().zip(&prev.z).map(|(a, b)| a - b).collect();
                let sigma = dot(&d, &d, self.n).sqrt();
                sol.s = prev.s + if self.backward { -sigma } else { sigma };
                self.queue_events(&prev, &sol, sigma);
                self.points.push(sol);
                self.end = Some("reached the range's end");
                self.advance();
                Vec::new()
            }
            Task::Switch {
                at,
                t,
                sigma,
                tries,
            } => {
                let n = self.n;
                let half = n / 2;
                let gap = (0..half)
                    .map(|k| {
                        (sol.z[2 * k] - sol.z[2 * (k + half)])
                            .hypot(sol.z[2 * k + 1] - sol.z[2 * (k + half) + 1])
                    })
                    .fold(0.0, f64::max);
                if gap < 1e-6 * (1.0 + inf_norm(&sol.z)) {
                    // Back on the period-n orbit: step further out.
                    return self.switch_again(*at, t, sigma, tries);
                }
                orient(&mut sol, &t, n);
                sol.s = sigma;
                let mut start = *at;
                start.t = t;
                self.points.push(start);
                self.points.push(sol);
                self.ds = sigma;
                self.advance();
                Vec::new()
            }
        }
    }

    fn switch_again(&mut self, at: Sol, t: Vec<f64>, sigma: f64, tries: u32) -> Vec<Spawn<P>> {
        if tries >= 4 {
            self.stop("no period-2n orbit found");
            return Vec::new();
        }
        let sigma = 2.0 * sigma;
        let z = at.z.clone();
        self.task = Some(Task::Switch {
            at: Box::new(at),
            t: t.clone(),
            sigma,
            tries: tries + 1,
        });
        self.predict(&z, &t, sigma);
        Vec::new()
    }

    /// After a point or a refinement: the next refinement, the next step,
    /// or the end.
    fn advance(&mut self) {
        if self.queue.is_empty() && self.end.is_some() {
            let why = self.end.expect("checked");
            self.stop(why);
        } else {
            self.next_step();
        }
    }

    fn refined(&mut self, test: Test, best: Sol, o: &Options) -> Vec<Spawn<P>> {
        let mut spawn = Vec::new();
        let n = self.n;
        // A period-2m branch turning where its orbit is the period-m orbit
        // twice: the period doubling it is born at, not a fold. Beyond it
        // lie only copies (the other phase, or the m-orbit doubly covered).
        if test == Test::Fold && halved(&best.z, n) {
            self.queue.clear();
            if self.points.len() > 1 {
                self.points.pop();
            }
            self.stop("met the period doubling it is born at");
            return spawn;
        }
        let doubling = test == Test::Doubling;
        if doubling && 2 * n as u32 <= o.max_period {
            let (at, t) = doubled(&best);
            spawn.push(Spawn::Child {
                parent: self.branch,
                at,
                t,
                base: self.base.clone(),
            });
        }
        self.bifs.push((test, best));
        self.advance();
        spawn
    }

    /// Queue a refinement for every test whose sign differs at `a` and `b`.
    fn queue_events(&mut self, a: &Sol, b: &Sol, sigma: f64) {
        for test in Test::ALL {
            let (fa, fb) = (test.value(a), test.value(b));
            if fa.is_finite() && fb.is_finite() && (fa < 0.0) != (fb < 0.0) && fa != 0.0 {
                self.queue.push_back(Refine {
                    test,
                    a: a.clone(),
                    lo: (0.0, fa, a.clone()),
                    hi: (sigma, fb, b.clone()),
                    kept: 0,
                    iters: 0,
                });
            }
        }
    }
}

/// The forward-difference step in λ.
/// True if the period-`n` orbit `z` (u₀ … u_{n−1}, λ) is a period-n/2 orbit
/// twice: u_k = u_{k+n/2} within 1 % of the orbit's size.
fn halved(z: &[f64], n: usize) -> bool {
    if n % 2 == 1 {
        return false;
    }
    let h = n / 2;
    let scale = 1.0 + inf_norm(&z[..2 * n]);
    (0..2 * h).all(|i| (z[i] - z[i + 2 * h]).abs() < 1e-2 * scale)
}

fn fd_step(l: f64) -> f64 {
    1e-7 * (1.0 + l.abs())
}

/// The next trial arclength of a refinement.
fn falsi(r: &Refine) -> f64 {
    let ((s0, f0, _), (s1, f1, _)) = (&r.lo, &r.hi);
    let s = if (f1 - f0).abs() > 0.0 {
        s0 - f0 * (s1 - s0) / (f1 - f0)
    } else {
        0.5 * (s0 + s1)
    };
    // Stay strictly inside the bracket.
    let (lo, hi) = (s0.min(*s1), s0.max(*s1));
    let margin = 1e-3 * (hi - lo);
    s.clamp(lo + margin, hi - margin)
}

/// Point `sol`'s tangent the way of `t`.
fn orient(sol: &mut Sol, t: &[f64], n: usize) {
    if dot(&sol.t, t, n) < 0.0 {
        sol.t.iter_mut().for_each(|v| *v = -*v);
    }
}

/// The period-n orbit `s` written as a period-2n one, and the direction
/// the period-2n branch leaves it in: the eigenvector w of M for −1,
/// carried along the orbit (w_{k+1} = J_k w_k, so that w_n = −w₀).
fn doubled(s: &Sol) -> (Sol, Vec<f64>) {
    let n = s.segs.len();
    let js: Vec<Mat2> = s.segs.iter().map(|g| g.jac).collect();
    let mut w = doubling_direction(&monodromy(&js));
    let mut t = Vec::with_capacity(4 * n + 1);
    let mut z = Vec::with_capacity(4 * n + 1);
    for k in 0..2 * n {
        t.extend(w);
        w = apply(&js[k % n], w);
        z.extend([s.z[2 * (k % n)], s.z[2 * (k % n) + 1]]);
    }
    t.push(0.0);
    z.push(s.lambda());
    let mut segs = s.segs.clone();
    segs.extend(s.segs.iter().copied());
    let at = Sol {
        z,
        stats: orbit_stats(&segs),
        segs,
        iters: s.iters,
        t: Vec::new(),
        s: 0.0,
    };
    (at, normalized(t, 2 * n))
}

/// Continue a branch from every seed, all side by side in the engine's
/// lanes, switching onto period-2n branches at period doublings.
pub fn continue_branches<M: Model>(
    model: &M,
    seeds: &[Seed<M::Params>],
    o: &Options,
) -> Result<Continued<M::Params>> {
    let sh = Shooter::new(model, &o.param, o.tol, o.threads);
    let mut runs: Vec<Run<M::Params>> = Vec::new();
    for (i, seed) in seeds.iter().enumerate() {
        let l = seed.params.get(&o.param)?;
        let mut z: Vec<f64> = seed.orbit.iter().flat_map(|&(x, v)| [x, v]).collect();
        z.push(l);
        let mut run = Run::new(i as u32, i, seed.params.clone(), seed.orbit.len(), o.ds);
        run.task = Some(Task::Seed);
        run.newton = Some(Newton::natural(z, l, None));
        runs.push(run);
    }
    let mut next_id = seeds.len() as u32;
    loop {
        let active: Vec<usize> = (0..runs.len())
            .filter(|&i| runs[i].task.is_some())
            .collect();
        if active.is_empty() {
            break;
        }
        let mut requests = Vec::new();
        let mut spans = Vec::new();
        for &i in &active {
            let r = runs[i].requests(&sh)?;
            spans.push((i, requests.len(), r.len()));
            requests.extend(r);
        }
        let segs = sh.segments(&requests);
        let mut spawns = Vec::new();
        for (i, at, len) in spans {
            spawns.extend(runs[i].feed(&segs[at..at + len], o));
        }
        for s in spawns {
            match s {
                Spawn::Backward(b) => runs.push(b),
                Spawn::Child {
                    parent,
                    at,
                    t,
                    base,
                } => {
                    // The limit is per seed, so that a seed's branches do not
                    // depend on the seeds beside it.
                    let origin = runs
                        .iter()
                        .find(|r| r.branch == parent)
                        .map_or(0, |r| r.seed);
                    if runs.iter().filter(|r| r.seed == origin).count() >= 2 * o.max_branches {
                        continue;
                    }
                    // One child per period doubling, though both
                    // directions of a branch may refine it.
                    let (n, at_lambda) = (at.segs.len(), at.lambda());
                    let dup = runs.iter().any(|r| {
                        r.parent == Some(parent)
                            && r.n == n
                            && r.born_at.is_some_and(|l| (l - at_lambda).abs() < 1e-6)
                    });
                    if dup {
                        continue;
                    }
                    let mut child = Run::new(next_id, origin, base, n, o.ds);
                    child.parent = Some(parent);
                    child.born_at = Some(at_lambda);
                    let sigma = (0.1 * o.ds).max(1e-4);
                    child.predict(&at.z, &t, sigma);
                    child.task = Some(Task::Switch {
                        at: Box::new(at),
                        t,
                        sigma,
                        tries: 0,
                    });
                    next_id += 1;
                    runs.push(child);
                }
            }
        }
    }
    let failed_seeds = (0..seeds.len())
        .filter(|&i| runs[i].end == Some(SEED_FAILED))
        .collect();
    Ok(assemble(&sh, runs, failed_seeds))
}

/// The runs' points and bifurcations as rows, by branch.
fn assemble<M: Model>(
    sh: &Shooter<M>,
    runs: Vec<Run<M::Params>>,
    failed_seeds: Vec<usize>,
) -> Continued<M::Params> {
    let mut ids: Vec<u32> = runs.iter().map(|r| r.branch).collect();
    ids.sort_unstable();
    ids.dedup();
    let mut out = Continued {
        points: Vec::new(),
        bifurcations: Vec::new(),
        branches: Vec::new(),
        failed_seeds,
        undamped_points: 0,
    };
    // A child whose switch failed leaves no branch; its parent's
    // bifurcation then names no child.
    let live: Vec<u32> = ids
        .iter()
        .copied()
        .filter(|&id| runs.iter().any(|r| r.branch == id && !r.points.is_empty()))
        .collect();
    for id in live {
        let parts: Vec<&Run<M::Params>> = runs.iter().filter(|r| r.branch == id).collect();
        let fwd = parts.iter().find(|r| !r.backward).copied();
        let back = parts.iter().find(|r| r.backward).copied();
        let closed = fwd.is_some_and(|r| r.end == Some("closed on itself"));
        let mut sols: Vec<&Sol> = Vec::new();
        let mut bifs: Vec<&(Test, Sol)> = Vec::new();
        let mut ends = Vec::new();
        if let Some(b) = back.filter(|_| !closed) {
            sols.extend(b.points.iter().skip(1).rev());
            bifs.extend(b.bifs.iter().rev());
            ends.push(b.end.unwrap_or("running"));
        }
        if let Some(f) = fwd {
            sols.extend(f.points.iter());
            bifs.extend(f.bifs.iter());
            ends.push(f.end.unwrap_or("running"));
        }
        let first = parts[0];
        let n = first.n as u32;
        let base = &first.base;
        let at = |s: &Sol| {
            sh.at(base, s.lambda())
                .expect("the parameter was set before")
        };
        for (k, s) in sols.iter().enumerate() {
            let f = &s.stats.floquet;
            if f.neimark_sacker_possible() {
                out.undamped_points += 1;
            }
            out.points.push(BranchPoint {
                branch: id,
                index: k as u32,
                arclength: s.s,
                params: at(s),
                period: n,
                stable: f.stable(),
                multipliers: f.multipliers,
                det_residual: s.stats.det_residual,
                newton_iterations: s.iters,
                x_rms: s.stats.x_rms,
                x_min: s.stats.x_min,
                x_max: s.stats.x_max,
                regime: s.stats.regime,
                u0: s.u0(),
            });
        }
        let mut rows: Vec<Bifurcation<M::Params>> = bifs
            .iter()
            .map(|(test, s)| Bifurcation {
                branch: id,
                kind: test.kind(),
                params: at(s),
                period: n,
                x_rms: s.stats.x_rms,
                x_min: s.stats.x_min,
                x_max: s.stats.x_max,
                multipliers: s.stats.floquet.multipliers,
                u0: s.u0(),
                arclength: s.s,
                edge: match test {
                    Test::Graze { edge, .. } => *edge,
                    _ => f64::NAN,
                },
                child: None,
            })
            .collect();
        rows.sort_by(|a, b| a.arclength.total_cmp(&b.arclength));
        // A bifurcation seen by both directions of a closed or short branch
        // once.
        rows.dedup_by(|a, b| {
            a.kind == b.kind
                && (a.arclength - b.arclength).abs() < 1e-6
                && a.edge.to_bits() == b.edge.to_bits()
        });
        for r in rows
            .iter_mut()
            .filter(|r| r.kind == BifurcationKind::PeriodDoubling)
        {
            let l = r.params.get(&sh.param).unwrap_or(f64::NAN);
            r.child = runs
                .iter()
                .find(|c| {
                    c.parent == Some(id)
                        && !c.points.is_empty()
                        && c.born_at.is_some_and(|cl| (cl - l).abs() < 1e-6)
                })
                .map(|c| c.branch);
        }
        out.bifurcations.extend(rows);
        out.branches.push(BranchSummary {
            branch: id,
            seed: first.seed,
            parent: first.parent,
            period: n,
            points: sols.len(),
            ends,
        });
    }
    out
}

/// Name, for each jump of a sweep, the fold or period doubling it falls
/// off (or the grazing, for a jump in the contact regime alone): a
/// bifurcation of the branch the sweep was on before the jump (a
/// branch of the jump's line and the `before` side's period, passing ω
/// before the jump stably at the `before` side's x_rms within 1 %), or the
/// period doubling that branch was born at (the period-n branch holding
/// the `after` state of a 2n → n jump), lying between the two cases of
/// the jump (with 2e-3 to spare). A jump from a
/// state that is not periodic (a chaotic attractor's crisis) is left
/// unexplained, as is one with no such bifurcation: never the nearest
/// fold of another branch.
pub fn explain<P: Named>(
    jumps: &mut [crate::analysis::sweep::JumpRow],
    c: &Continued<P>,
    line_param: Option<&str>,
) {
    use crate::engine::record::{Class, Status};
    for j in jumps.iter_mut() {
        j.bifurcation = None;
        let b4 = &j.before;
        if b4.class != Class::Periodic || b4.status != Status::Ok || b4.period == 0 {
            continue;
        }
        let on_line = |p: &P| line_param.is_none_or(|n| p.get(n).ok() == Some(j.line_value));
        let omega = |p: &P| p.get("omega").unwrap_or(f64::NAN);
        let (lo, hi) = (
            j.omega_before.min(j.omega_after) - 2e-3,
            j.omega_before.max(j.omega_after) + 2e-3,
        );
        // Does branch `id` hold state `side` at `w`?
        let holds_at = |id: u32, at: f64, side: &crate::analysis::sweep::Side| {
            c.points.windows(2).any(|w| {
                let (a, b) = (&w[0], &w[1]);
                let (wa, wb) = (omega(&a.params), omega(&b.params));
                a.branch == id
                    && b.branch == id
                    && a.stable
                    && b.stable
                    && a.period == side.period
                    && (wa - at) * (wb - at) <= 0.0
                    && {
                        let th = if wb != wa { (at - wa) / (wb - wa) } else { 0.0 };
                        let x = a.x_rms + th * (b.x_rms - a.x_rms);
                        (x - side.x_rms).abs() < 1e-2 * side.x_rms.abs().max(1e-9)
                    }
            })
        };
        let holds = |id: u32| holds_at(id, j.omega_before, b4);
        // A period-2n state falling back onto the period-n orbit it was
        // born of.
        let halving = j.after.class == Class::Periodic
            && j.after.status == Status::Ok
            && 2 * j.after.period == b4.period;
        j.bifurcation = c
            .bifurcations
            .iter()
            .filter(|b| match b.kind {
                BifurcationKind::Fold | BifurcationKind::PeriodDoubling => true,
                // A jump in the contact regime alone: the orbit grazes.
                BifurcationKind::Grazing => j.changed == "regime",
            })
            .filter(|b| on_line(&b.params) && (lo..=hi).contains(&omega(&b.params)))
            .filter(|b| {
                // Off the before-state's own branch, or, for a period-2n
                // state, the period doubling its branch was born at (a
                // sweep leaving the cascade the way it came in).
                (b.period == b4.period && holds(b.branch))
                    || (b.kind == BifurcationKind::PeriodDoubling
                        && 2 * b.period == b4.period
                        && (b.child.is_some_and(holds)
                            || (halving && holds_at(b.branch, j.omega_after, &j.after))))
            })
            .min_by(|a, b| {
                (omega(&a.params) - j.omega_jump)
                    .abs()
                    .total_cmp(&(omega(&b.params) - j.omega_jump).abs())
            })
            .map(|b| (b.kind.as_str(), omega(&b.params)));
    }
}
