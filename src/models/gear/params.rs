//! The gear model's parameters by name (docs/MODEL.md's symbols), its
//! presets, and the choices of form and STE shape.

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, exact, nearest};
use crate::models::Named;

/// Which equation of motion is integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Form {
    /// The seed paper's Eq. 8, state (x, x′).
    Relative,
    /// The seed paper's Eq. 17, state (y, y′) with y = x + e.
    Absolute,
}

/// The static transmission error shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Ste {
    /// `e = e_0 + Σ e_rj cos(jωt + φ_rj)`.
    Sine,
    /// `e = −a s²`, s the pinion angle from the middle of the mesh cycle.
    Parabolic,
}

macro_rules! text_enum {
    ($t:ty, $what:expr, $($v:ident => $s:expr),+) => {
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(match self { $(Self::$v => $s),+ })
            }
        }
        impl FromStr for $t {
            type Err = Error;
            fn from_str(s: &str) -> Result<Self> {
                match s { $($s => Ok(Self::$v),)+
                    _ => Err(Error::Parse { name: $what.into(), text: s.into(),
                        why: format!("expected one of: {}", [$($s),+].join(", ")) }) }
            }
        }
    };
}
text_enum!(Form, "form", Relative => "relative", Absolute => "absolute");
text_enum!(Ste, "ste", Sine => "sine", Parabolic => "parabolic");

/// One harmonic `amp · cos(jωt + phase)` of a fluctuating quantity.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Harmonic {
    pub amp: f64,
    pub phase: f64,
}

/// One case of the gear model: every parameter of docs/MODEL.md, with ω.
///
/// Harmonic `j` of λ_p, λ_g, k and the sine STE is element `j − 1` of the
/// vectors; parameters are read and written by docs/MODEL.md's names
/// ([`Params::get`], [`Params::set`]): `lambda_pa1`, `phi_p1`, `k_a2`, ….
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub omega: f64,
    pub xi: f64,
    pub eta: f64,
    pub f_p: f64,
    pub lambda_p: Vec<Harmonic>,
    pub lambda_g: Vec<Harmonic>,
    pub k: Vec<Harmonic>,
    pub e_0: f64,
    pub e_r: Vec<Harmonic>,
    pub a: f64,
    pub n_p: f64,
}

/// Names of the built-in parameter presets.
pub const PRESETS: [&str; 2] = ["paper", "paper-light"];

/// The four harmonic families: (amplitude prefix, phase prefix).
const FAMILIES: [(&str, &str); 4] = [
    ("lambda_pa", "phi_p"),
    ("lambda_ga", "phi_g"),
    ("k_a", "phi_k"),
    ("e_r", "phi_r"),
];
const SCALARS: [&str; 7] = ["omega", "xi", "eta", "f_p", "e_0", "a", "n_p"];

impl Params {
    /// docs/MODEL.md's defaults (the `paper` preset) at ω = 0.5.
    pub fn paper() -> Self {
        let h = |amp, phase| vec![Harmonic { amp, phase }];
        Params {
            omega: 0.5,
            xi: 0.03,
            eta: 0.75,
            f_p: 2.0,
            lambda_p: h(0.01, 0.0),
            lambda_g: h(0.01, 0.0),
            k: h(0.5, -4.0 * PI / 5.0),
            e_0: 0.0,
            e_r: h(0.5, 0.0),
            a: 10.0,
            n_p: 10.0,
        }
    }

    /// A named preset (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "paper" => Ok(Self::paper()),
            // docs/MODEL.md: the interesting dynamics is at mean load F̄ ≈ 0.3.
            "paper-light" => Ok(Params {
                f_p: 0.171,
                ..Self::paper()
            }),
            _ => Err(Error::UnknownPreset {
                name: name.into(),
                known: PRESETS.join(", "),
            }),
        }
    }

    /// Highest harmonic index present in any family.
    pub fn harmonics(&self) -> usize {
        [&self.lambda_p, &self.lambda_g, &self.k, &self.e_r]
            .iter()
            .map(|v| v.len())
            .max()
            .unwrap_or(0)
    }

    fn family(&self, f: usize) -> &Vec<Harmonic> {
        [&self.lambda_p, &self.lambda_g, &self.k, &self.e_r][f]
    }

    fn family_mut(&mut self, f: usize) -> &mut Vec<Harmonic> {
        match f {
            0 => &mut self.lambda_p,
            1 => &mut self.lambda_g,
            2 => &mut self.k,
            _ => &mut self.e_r,
        }
    }

    /// Parameter names in column order, harmonics up to `harmonics`.
    pub fn names(harmonics: usize) -> Vec<String> {
        let mut v: Vec<String> = SCALARS[..4].iter().map(|s| s.to_string()).collect();
        for j in 1..=harmonics.max(1) {
            for (amp, ph) in FAMILIES {
                v.push(format!("{amp}{j}"));
                v.push(format!("{ph}{j}"));
            }
        }
        v.extend(SCALARS[4..].iter().map(|s| s.to_string()));
        v
    }

    /// Split `lambda_pa2` into (family 0, amplitude, harmonic 2).
    fn parse_harmonic(name: &str) -> Option<(usize, bool, usize)> {
        for (f, (amp, ph)) in FAMILIES.iter().enumerate() {
            for (prefix, is_amp) in [(amp, true), (ph, false)] {
                if let Some(rest) = name.strip_prefix(prefix)
                    && let Ok(j) = rest.parse::<usize>()
                    && (1..=64).contains(&j)
                    && !rest.starts_with('0')
                {
                    return Some((f, is_amp, j));
                }
            }
        }
        None
    }

    /// The value of a parameter by its docs/MODEL.md name.
    pub fn get(&self, name: &str) -> Result<f64> {
        let v = match name {
            "omega" => self.omega,
            "xi" => self.xi,
            "eta" => self.eta,
            "f_p" => self.f_p,
            "e_0" => self.e_0,
            "a" => self.a,
            "n_p" => self.n_p,
            _ => {
                let (f, is_amp, j) = Self::parse_harmonic(name).ok_or_else(|| unknown(name))?;
                let h = self.family(f).get(j - 1).copied().unwrap_or_default();
                if is_amp { h.amp } else { h.phase }
            }
        };
        Ok(v)
    }

    /// Set a parameter by its docs/MODEL.md name, checking the value.
    pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
        check_value(name, value)?;
        match name {
            "omega" => self.omega = value,
            "xi" => self.xi = value,
            "eta" => self.eta = value,
            "f_p" => self.f_p = value,
            "e_0" => self.e_0 = value,
            "a" => self.a = value,
            "n_p" => self.n_p = value,
            _ => {
                let (f, is_amp, j) = Self::parse_harmonic(name).ok_or_else(|| unknown(name))?;
                let fam = self.family_mut(f);
                if fam.len() < j {
                    fam.resize(j, Harmonic::default());
                }
                if is_amp {
                    fam[j - 1].amp = value
                } else {
                    fam[j - 1].phase = value
                }
            }
        }
        Ok(())
    }

    /// Check every parameter (see [`Params::set`] for the rules).
    pub fn validate(&self) -> Result<()> {
        for name in Self::names(self.harmonics()) {
            check_value(&name, self.get(&name)?)?;
        }
        Ok(())
    }

    /// Mean load F̄ = f_p (1 + η) (the constant part of F).
    pub fn mean_load(&self) -> f64 {
        self.f_p * (1.0 + self.eta)
    }
}

fn unknown(name: &str) -> Error {
    let known = Params::names(1);
    Error::UnknownParameter {
        name: name.into(),
        hint: nearest(name, known.iter().map(|s| s.as_str())),
    }
}

fn check_value(name: &str, value: f64) -> Result<()> {
    let bad = |why: &str| {
        Err(Error::InvalidValue {
            name: name.into(),
            value: exact(value),
            why: why.into(),
        })
    };
    if !value.is_finite() {
        return bad("must be a finite number");
    }
    match name {
        "omega" if value <= 0.0 => bad("the mesh frequency must be > 0"),
        "xi" if value < 0.0 => bad("the damping ratio must be >= 0"),
        "eta" if value < 0.0 => bad("the inertia ratio must be >= 0"),
        "n_p" if value <= 0.0 => bad("the tooth number must be > 0"),
        "omega" if value > 1e3 => bad("the mesh frequency must be <= 1000"),
        _ => Ok(()),
    }
}

impl Named for Params {
    fn get(&self, name: &str) -> Result<f64> {
        Params::get(self, name)
    }
    fn set(&mut self, name: &str, v: f64) -> Result<()> {
        Params::set(self, name, v)
    }
    fn validate(&self) -> Result<()> {
        Params::validate(self)
    }
    fn names(harmonics: usize) -> Vec<String> {
        Params::names(harmonics)
    }
    fn harmonics(&self) -> usize {
        Params::harmonics(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::oscillator::Oscillator;
    use crate::models::gear::Gear;

    #[test]
    fn names_round_trip() {
        let mut p = Params::paper();
        for (i, n) in Params::names(2).iter().enumerate() {
            p.set(n, 0.001 * (i + 1) as f64).unwrap();
            assert_eq!(p.get(n).unwrap(), 0.001 * (i + 1) as f64, "{n}");
        }
        assert_eq!(p.harmonics(), 2);
        assert!(p.set("k_a0", 1.0).is_err());
        assert!(p.set("omega", 0.0).is_err());
        assert!(p.set("xi", f64::NAN).is_err());
        assert!(matches!(
            p.set("k_a", 1.0),
            Err(Error::UnknownParameter { .. })
        ));
    }

    #[test]
    fn mean_damping_of_the_paper_preset() {
        let g = Gear::new(Form::Relative, Ste::Sine, [&Params::paper()]);
        assert!((g.mean_trace(&Params::paper()) + 0.10500525).abs() < 1e-12);
    }
}
