//! The gear-pair model of `docs/MODEL.md`: parameters named by its symbols, the two
//! STE shapes, both equations of motion, written once over [`Real`].
//!
//! Relative form (state x, x′): `x″ + D x′ + K f(x) = F − e″`.
//! Absolute form (state y = x + e, y′): `y″ + D y′ + K f(y − e) = F + D e′`.
//! With the parabolic STE the relative form needs the velocity jump
//! `Δx′ = −4π a ω / N_p²` at each mesh-cycle boundary, which falls at τ = T/2
//! (see [`crate::engine::oscillator`]); the absolute form needs nothing special.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::engine::oscillator::{Eval, Oscillator};

use crate::lanes::Real;
use crate::models::Model;

mod params;
pub use params::{Form, Harmonic, PRESETS, Params, Ste};

/// What a gear scenario fixes besides the parameters: the equation of
/// motion and the STE shape (the scenario JSON's `form` and `ste`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct GearSetup {
    pub form: Form,
    pub ste: Ste,
}

impl Model for Gear {
    const NAME: &'static str = "gear";
    const SWEEP_OMEGA: &'static str = "0.01:1:199";
    const GRID_AXES: &'static [(&'static str, &'static str)] =
        &[("omega", "0.05:1:96"), ("f_p", "0.1:2:5")];
    type Setup = GearSetup;
    fn build(setup: &GearSetup, harmonics: usize) -> Self {
        Gear {
            form: setup.form,
            ste: setup.ste,
            harmonics: harmonics.max(1),
        }
    }
    fn labels(setup: &GearSetup) -> Vec<(&'static str, String)> {
        vec![
            ("form", setup.form.to_string()),
            ("ste", setup.ste.to_string()),
        ]
    }
    fn headline() -> &'static [&'static str] {
        &["omega", "f_p", "a"]
    }
    fn offset(&self, p: &Params, tau: f64) -> (f64, f64) {
        self.ste_value(p, tau)
    }
}

/// The gear model in one form with one STE shape, as an [`Oscillator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gear {
    pub form: Form,
    pub ste: Ste,
    /// Harmonics carried by every lane (the maximum over the run's cases).
    pub harmonics: usize,
}

/// One harmonic's amplitude split into `A cos φ` and `A sin φ`, lane-wise,
/// so `A cos(jθ + φ) = c·cos jθ − s·sin jθ` needs no per-stage trigonometry.
#[derive(Clone, Copy, Debug)]
pub struct HarmLanes<R> {
    pub pc: R,
    pub ps: R,
    pub gc: R,
    pub gs: R,
    pub kc: R,
    pub ks: R,
    pub ec: R,
    pub es: R,
}

/// The gear parameters of a batch of lanes, pre-combined for the right-hand side.
#[derive(Clone, Debug)]
pub struct GearLanes<R> {
    pub omega: R,
    pub two_xi: R,
    pub eta: R,
    pub inv_1p_eta: R,
    pub f_p: R,
    pub e_0: R,
    /// `−a` (parabolic STE).
    pub neg_a: R,
    /// ω / N_p: s = (ω/N_p) τ.
    pub w_np: R,
    /// 2·(−a)·ω/N_p: e′ per unit s and, times ω/N_p, the parabolic e″.
    pub two_na_w: R,
    /// Harmonic 1, then 2, 3, … (Chebyshev recurrence on cos θ, sin θ).
    pub h: Vec<HarmLanes<R>>,
}

impl Gear {
    /// The time-only part at `tau` from (sin ωτ, cos ωτ): [`Oscillator::drive`]
    /// and [`Oscillator::drive_near`] differ only in how they get the phase.
    #[inline(always)]
    fn drive_from<R: Real>(&self, l: &GearLanes<R>, tau: R, (s1, c1): (R, R)) -> GearDrive<R> {
        let one = R::splat(1.0);
        let zero = R::splat(0.0);
        // The relative form needs e″ only (folded into the load term), not
        // e and e′ (nor the sums behind e′).
        let rel = self.form == Form::Relative;
        let h1 = &l.h[0];
        let mut lp = one + h1.pc * c1 - h1.ps * s1;
        let mut lg = one + h1.gc * c1 - h1.gs * s1;
        let mut k = one + h1.kc * c1 - h1.ks * s1;
        // Sine STE sums: Σ A cos(jθ+φ), Σ j A sin(jθ+φ), Σ j² A cos(jθ+φ).
        let mut osc = h1.ec * c1 - h1.es * s1;
        let mut sin_sum = if rel { zero } else { h1.ec * s1 + h1.es * c1 };
        let mut cos2_sum = osc;
        if self.harmonics > 1 {
            // cos jθ, sin jθ by the Chebyshev recurrence, no trigonometry.
            let two_c = R::splat(2.0) * c1;
            let (mut cp, mut sp, mut c, mut s) = (one, R::splat(0.0), c1, s1);
            for j in 1..self.harmonics {
                (cp, sp, c, s) = (c, s, two_c * c - cp, two_c * s - sp);
                let h = &l.h[j];
                lp += h.pc * c - h.ps * s;
                lg += h.gc * c - h.gs * s;
                k += h.kc * c - h.ks * s;
                if self.ste == Ste::Sine {
                    let jj = R::splat((j + 1) as f64);
                    let o = h.ec * c - h.es * s;
                    osc += o;
                    if !rel {
                        sin_sum += jj * (h.ec * s + h.es * c);
                    }
                    cos2_sum += jj * jj * o;
                }
            }
        }
        let lam = lp.mul_add(lp, l.eta * lg * lg);
        let d = l.two_xi * lam;
        let kk = lam * k * l.inv_1p_eta;
        let f = l.f_p * l.eta.mul_add(lg, lp);
        // e″ before the return and e, e′ after it: with one match for all
        // three the compiler kept e and e′ (4 % more instructions).
        let edd = match self.ste {
            Ste::Parabolic => l.two_na_w * l.w_np,
            Ste::Sine => -(l.omega * l.omega * cos2_sum),
        };
        if rel {
            return GearDrive {
                e: zero,
                ed: zero,
                edd: zero,
                d,
                kk,
                f: f - edd,
            };
        }
        let (e, ed) = match self.ste {
            Ste::Parabolic => {
                let s = l.w_np * tau;
                (l.neg_a * s * s, l.two_na_w * s)
            }
            Ste::Sine => (l.e_0 + osc, -(l.omega * sin_sum)),
        };
        GearDrive {
            e,
            ed,
            edd,
            d,
            kk,
            f,
        }
    }

    /// A gear model able to hold the harmonics of all `cases`.
    pub fn new<'a>(form: Form, ste: Ste, cases: impl IntoIterator<Item = &'a Params>) -> Self {
        let harmonics = cases.into_iter().map(Params::harmonics).max().unwrap_or(1);
        Gear {
            form,
            ste,
            harmonics: harmonics.max(1),
        }
    }

    /// The STE e and e′ of case `p` at in-period time τ ∈ [−T/2, T/2] (τ = 0
    /// at the strobe times), for outputs such as [`crate::engine::trace`]: the sine
    /// STE's Fourier sum, or the parabolic `e = −a s²` with `s = ωτ/N_p`
    /// (at τ = T/2 its e′ is the value before the mesh-cycle jump, at −T/2
    /// the one after). Scalar; the integrator uses the lane version.
    pub fn ste_value(&self, p: &Params, tau: f64) -> (f64, f64) {
        match self.ste {
            Ste::Parabolic => {
                let w_np = p.omega / p.n_p;
                let s = w_np * tau;
                (-p.a * s * s, -2.0 * p.a * w_np * s)
            }
            Ste::Sine => p
                .e_r
                .iter()
                .enumerate()
                .fold((p.e_0, 0.0), |(e, ed), (j, h)| {
                    let jw = (j + 1) as f64 * p.omega;
                    let th = jw * tau + h.phase;
                    (e + h.amp * th.cos(), ed - jw * h.amp * th.sin())
                }),
        }
    }

    /// The right-hand side from its time-only part `g`, with the dead zone
    /// `dz` (value and slope).
    #[inline(always)]
    fn respond<R: Real>(&self, g: &GearDrive<R>, y: R, v: R, dz: impl Fn(R) -> (R, R)) -> Eval<R> {
        let GearDrive {
            e,
            ed,
            edd,
            d,
            kk,
            f,
        } = *g;
        match self.form {
            Form::Relative => {
                let (fx, dfx) = dz(y);
                // `f` holds f − e″ here ([`Oscillator::drive`]): the same
                // operations, in the same order, as f − e″ − d·v − kk·fx.
                let acc = f - d * v - kk * fx;
                Eval {
                    acc,
                    dacc_dy: -kk * dfx,
                    dacc_dv: -d,
                    x: y,
                    xd: v,
                    xdd: acc,
                }
            }
            Form::Absolute => {
                let x = y - e;
                let (fx, dfx) = dz(x);
                let acc = d.mul_add(ed - v, f) - kk * fx;
                Eval {
                    acc,
                    dacc_dy: -kk * dfx,
                    dacc_dv: -d,
                    x,
                    xd: v - ed,
                    xdd: acc - edd,
                }
            }
        }
    }
}

/// The time-only part of the gear's right-hand side ([`Oscillator::drive`]):
/// the STE e, e′, e″, the damping 2ξΛ, the stiffness term Λk/(1+η) and the
/// load term. In the relative form only the last three: the load term less
/// e″, with e, e′, e″ zero.
#[derive(Clone, Copy, Debug)]
pub struct GearDrive<R> {
    e: R,
    ed: R,
    edd: R,
    d: R,
    kk: R,
    f: R,
}

/// Dead zone of half-width 1: f(u) = u − clamp(u, −1, 1), and f′(u).
#[inline(always)]
pub fn dead_zone<R: Real>(u: R) -> (R, R) {
    let one = R::splat(1.0);
    let f = u - u.min(one).max(-one);
    let df = R::select(u.abs().gt(one), one, R::splat(0.0));
    (f, df)
}

/// The dead zone's smooth branch of contact mode m ∈ {−1, 0, +1}, continued
/// past its edges: f_m(u) = |m|·u − m, f_m′(u) = |m|.
#[inline(always)]
pub fn dead_zone_mode<R: Real>(u: R, m: R) -> (R, R) {
    let slope = m.abs();
    (slope.mul_add(u, -m), slope)
}

impl Oscillator for Gear {
    type Params = Params;
    type Lanes<R: Real> = GearLanes<R>;

    fn new_lanes<R: Real>(&self) -> GearLanes<R> {
        let z = R::splat(0.0);
        let mut l = GearLanes {
            omega: R::splat(1.0),
            two_xi: z,
            eta: z,
            inv_1p_eta: R::splat(1.0),
            f_p: z,
            e_0: z,
            neg_a: z,
            w_np: z,
            two_na_w: z,
            h: vec![
                HarmLanes {
                    pc: z,
                    ps: z,
                    gc: z,
                    gs: z,
                    kc: z,
                    ks: z,
                    ec: z,
                    es: z
                };
                self.harmonics
            ],
        };
        let p = Params::paper();
        for i in 0..R::LANES {
            self.load(&mut l, i, &p);
        }
        l
    }

    fn load<R: Real>(&self, l: &mut GearLanes<R>, i: usize, p: &Params) {
        let set = |r: &mut R, v: f64| *r = r.with_lane(i, v);
        set(&mut l.omega, p.omega);
        set(&mut l.two_xi, 2.0 * p.xi);
        set(&mut l.eta, p.eta);
        set(&mut l.inv_1p_eta, 1.0 / (1.0 + p.eta));
        set(&mut l.f_p, p.f_p);
        set(&mut l.e_0, p.e_0);
        set(&mut l.neg_a, -p.a);
        set(&mut l.w_np, p.omega / p.n_p);
        set(&mut l.two_na_w, 2.0 * -p.a * (p.omega / p.n_p));
        for (j, h) in l.h.iter_mut().enumerate() {
            let get = |v: &Vec<Harmonic>| v.get(j).copied().unwrap_or_default();
            let split = |h: Harmonic| (h.amp * h.phase.cos(), h.amp * h.phase.sin());
            let (pc, ps) = split(get(&p.lambda_p));
            let (gc, gs) = split(get(&p.lambda_g));
            let (kc, ks) = split(get(&p.k));
            let (ec, es) = split(get(&p.e_r));
            for (r, v) in [
                (&mut h.pc, pc),
                (&mut h.ps, ps),
                (&mut h.gc, gc),
                (&mut h.gs, gs),
                (&mut h.kc, kc),
                (&mut h.ks, ks),
                (&mut h.ec, ec),
                (&mut h.es, es),
            ] {
                set(r, v);
            }
        }
    }

    #[inline(always)]
    fn eval<R: Real>(&self, l: &GearLanes<R>, tau: R, y: R, v: R) -> Eval<R> {
        self.eval_at::<R, false>(l, &self.drive(l, tau), y, v, R::splat(0.0))
    }

    type Drive<R: Real> = GearDrive<R>;
    /// The time-only part of the right-hand side at τ: the mesh-cycle
    /// coefficients and the STE with its first two derivatives.
    #[inline(always)]
    fn drive<R: Real>(&self, l: &GearLanes<R>, tau: R) -> GearDrive<R> {
        // One sin_cos per drive (Verner's stages rotate one instead,
        // `drive_near`); |ωτ| ≤ 3π/2 (τ runs in [−T/2, T/2), a step past
        // T/2 at most T/4) keeps the reduction exact.
        self.drive_from(l, tau, (l.omega * tau).sin_cos())
    }

    #[inline(always)]
    fn phase<R: Real>(&self, l: &GearLanes<R>, tau: R) -> (R, R) {
        (l.omega * tau).sin_cos()
    }

    #[inline(always)]
    fn drive_near<R: Real>(
        &self,
        l: &GearLanes<R>,
        tau: R,
        (s0, c0): (R, R),
        dtau: R,
    ) -> GearDrive<R> {
        let (sd, cd) = (l.omega * dtau).sin_cos_small();
        let s = s0.mul_add(cd, c0 * sd);
        let c = c0.mul_add(cd, -(s0 * sd));
        self.drive_from(l, tau, (s, c))
    }

    #[inline(always)]
    fn eval_at<R: Real, const C: bool>(
        &self,
        _l: &GearLanes<R>,
        g: &GearDrive<R>,
        y: R,
        v: R,
        mode: R,
    ) -> Eval<R> {
        if C {
            self.respond(g, y, v, |u| dead_zone_mode(u, mode))
        } else {
            self.respond(g, y, v, dead_zone)
        }
    }

    fn switching(&self) -> bool {
        true
    }

    #[inline(always)]
    fn eval_mode<R: Real>(&self, l: &GearLanes<R>, tau: R, y: R, v: R, mode: R) -> Eval<R> {
        self.eval_at::<R, true>(l, &self.drive(l, tau), y, v, mode)
    }

    fn omega(&self, p: &Params) -> f64 {
        p.omega
    }

    fn with_omega(&self, p: &Params, omega: f64) -> Params {
        Params { omega, ..p.clone() }
    }

    fn half_jump(&self, p: &Params) -> Option<f64> {
        (self.form == Form::Relative && self.ste == Ste::Parabolic)
            .then(|| -4.0 * PI * p.a * p.omega / (p.n_p * p.n_p))
    }

    fn smooth_at_half(&self) -> bool {
        // A sum of harmonics of ωτ; the parabolic STE is e(τ) on one period.
        self.ste == Ste::Sine
    }

    fn to_state(&self, p: &Params, x: f64, v: f64) -> (f64, f64) {
        match (self.form, self.ste) {
            (Form::Relative, _) | (Form::Absolute, Ste::Parabolic) => (x, v),
            (Form::Absolute, Ste::Sine) => {
                // e(0) and e′(0) of the sine STE.
                let (e, ed) = p
                    .e_r
                    .iter()
                    .enumerate()
                    .fold((p.e_0, 0.0), |(e, ed), (j, h)| {
                        let jw = (j + 1) as f64 * p.omega;
                        (e + h.amp * h.phase.cos(), ed - jw * h.amp * h.phase.sin())
                    });
                (x + e, v + ed)
            }
        }
    }

    fn rest(&self, p: &Params) -> (f64, f64) {
        // Static deflection under the mean load with unit mean stiffness.
        let load = p.mean_load();
        let x = if load > 0.0 {
            1.0 + load
        } else if load < 0.0 {
            -1.0 + load
        } else {
            0.0
        };
        (x, 0.0)
    }

    fn mean_trace(&self, p: &Params) -> f64 {
        let msq = |v: &Vec<Harmonic>| 1.0 + v.iter().map(|h| 0.5 * h.amp * h.amp).sum::<f64>();
        -2.0 * p.xi * (msq(&p.lambda_p) + p.eta * msq(&p.lambda_g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_agree_on_the_acceleration_of_x() {
        // x″ from the relative form equals y″ − e″ from the absolute form.
        let p = Params::paper();
        let rel = Gear::new(Form::Relative, Ste::Sine, [&p]);
        let abs = Gear {
            form: Form::Absolute,
            ..rel
        };
        let (lr, la) = (rel.new_lanes::<f64>(), abs.new_lanes::<f64>());
        for &(tau, x, v) in &[(0.3, 2.5, 0.1), (-1.0, 0.2, -0.4), (2.0, -3.0, 1.0)] {
            let er = rel.eval(&lr, tau, x, v);
            // e(τ), e′(τ) for the sine STE of the paper preset.
            let th = p.omega * tau;
            let (e, ed) = (0.5 * th.cos(), -0.5 * p.omega * th.sin());
            let ea = abs.eval(&la, tau, x + e, v + ed);
            assert!((ea.x - x).abs() < 1e-14 && (ea.xd - v).abs() < 1e-14);
            assert!((ea.xdd - er.acc).abs() < 1e-12, "{} vs {}", ea.xdd, er.acc);
        }
    }
}
