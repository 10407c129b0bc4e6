//! The models the engine integrates, each implementing the engine's
//! [`Oscillator`](crate::engine::oscillator::Oscillator) or
//! [`Flow`](crate::engine::flow::Flow): the gear pair ([`gear`]), the Duffing
//! oscillator ([`duffing`]), the driven damped pendulum ([`pendulum`]) and
//! the Lorenz system ([`lorenz`]), with the published ensemble protocols
//! ([`protocols`]). Every model's parameters are set by name through one
//! interface ([`Named`]).

pub mod duffing;
pub mod gear;
pub mod lorenz;
pub mod pendulum;
pub mod protocols;

use serde::Serialize;

use crate::error::{Error, Result, nearest};

/// The models `--model` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelName {
    Gear,
    Duffing,
    Pendulum,
}

impl std::str::FromStr for ModelName {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "gear" => Ok(ModelName::Gear),
            "duffing" => Ok(ModelName::Duffing),
            "pendulum" => Ok(ModelName::Pendulum),
            _ => Err(Error::InvalidValue {
                name: "--model".into(),
                value: s.into(),
                why: format!(
                    "known models: gear, duffing, pendulum{}",
                    nearest(s, ["gear", "duffing", "pendulum"])
                ),
            }),
        }
    }
}

/// A model's parameters, by name.
pub trait Named: Clone + Send + Sync + std::fmt::Debug + Serialize {
    /// The model's name (`--model`).
    const MODEL: &'static str;
    /// Every parameter's name, ω first.
    const NAMES: &'static [&'static str];
    /// The parameters `--model` starts from.
    fn defaults() -> Self;
    /// The parameter `name`, if the model has it.
    fn field(&mut self, name: &str) -> Option<&mut f64>;
    /// Why a case cannot run, if it cannot.
    fn problem(&self) -> Option<(&'static str, f64, &'static str)>;

    /// The value of parameter `name`.
    fn get(&self, name: &str) -> Result<f64> {
        self.clone()
            .field(name)
            .map(|v| *v)
            .ok_or_else(|| unknown::<Self>(name))
    }

    /// Set parameter `name`.
    fn set(&mut self, name: &str, v: f64) -> Result<()> {
        *self.field(name).ok_or_else(|| unknown::<Self>(name))? = v;
        Ok(())
    }

    /// Check every value.
    fn validate(&self) -> Result<()> {
        for &n in Self::NAMES {
            let v = self.get(n)?;
            if !v.is_finite() {
                return Err(Error::InvalidValue {
                    name: n.into(),
                    value: v.to_string(),
                    why: "parameters must be finite".into(),
                });
            }
        }
        match self.problem() {
            Some((name, v, why)) => Err(Error::InvalidValue {
                name: name.into(),
                value: v.to_string(),
                why: why.into(),
            }),
            None => Ok(()),
        }
    }
}

fn unknown<P: Named>(name: &str) -> Error {
    Error::UnknownParameter {
        name: name.into(),
        hint: format!(
            "{} (the {} model has {})",
            nearest(name, P::NAMES.iter().copied()),
            P::MODEL,
            P::NAMES.join(", ")
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::duffing::DuffingParams;
    use crate::models::pendulum::PendulumParams;

    #[test]
    fn names_get_set_and_refuse() {
        let mut p = DuffingParams::defaults();
        p.set("gamma", 0.7).unwrap();
        assert_eq!(p.get("gamma").unwrap(), 0.7);
        let e = p.set("gama", 1.0).unwrap_err().to_string();
        assert!(e.contains("did you mean `gamma`"), "{e}");
        p.set("omega", f64::NAN).unwrap();
        assert!(p.validate().is_err());
        let mut q = PendulumParams::defaults();
        q.set("k", 0.0).unwrap();
        assert!(q.validate().unwrap_err().to_string().contains("stiffness"));
        assert!("lorenz".parse::<ModelName>().is_err());
        assert_eq!(
            "pendulum".parse::<ModelName>().unwrap(),
            ModelName::Pendulum
        );
    }
}
