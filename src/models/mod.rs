//! The models the engine integrates, each implementing the engine's
//! [`Oscillator`] or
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
use serde::de::DeserializeOwned;

use crate::engine::oscillator::Oscillator;
use crate::error::{Error, Result, exact, nearest};

/// The models `--model` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelName {
    Gear,
    Duffing,
    Pendulum,
}

impl std::fmt::Display for ModelName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ModelName::Gear => "gear",
            ModelName::Duffing => "duffing",
            ModelName::Pendulum => "pendulum",
        })
    }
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

/// A model the jobs can run: how a scenario names it and its fixed choices
/// (`Setup`: the gear model's form and STE shape), how its parameters are
/// named ([`Named`]), and the [`Oscillator`] the engine integrates for it.
///
/// Every job is generic over the model, chosen once where a scenario is
/// read (an `AnyScenario` of the plan layer), so every model gets the same
/// chunked, resumable, shardable runs and the same tables.
pub trait Model: Oscillator<Params: Named> + Clone + std::fmt::Debug + 'static {
    /// The model's name (`--model`, the scenario file's `model` key).
    const NAME: &'static str;
    /// What a scenario fixes besides the parameters, serialized in place
    /// in the scenario's JSON (the gear model's `form` and `ste`).
    type Setup: Clone + std::fmt::Debug + PartialEq + Send + Sync + Serialize + DeserializeOwned;

    /// The oscillator of `setup`, able to hold cases of up to `harmonics`
    /// harmonics per family.
    fn build(setup: &Self::Setup, harmonics: usize) -> Self;
    /// The string columns that identify the model of every case in the
    /// `cases` table, first after `chain, index` (gear: `form`, `ste`;
    /// the others: `model`).
    fn labels(setup: &Self::Setup) -> Vec<(&'static str, String)>;
    /// The parameters a one-line summary of a case shows.
    fn headline() -> &'static [&'static str];
    /// ω of a sweep when neither the scenario nor the flags give one.
    const SWEEP_OMEGA: &'static str = "0.5:2:151";
    /// The axes (name, range) of a grid given no axis of its own; none:
    /// one case.
    const GRID_AXES: &'static [(&'static str, &'static str)] = &[];
    /// The offset (e, e′) between the observed x and the absolute
    /// displacement y = x + e at in-period time τ (the gear model's STE; 0
    /// for the others), for dense traces.
    fn offset(&self, _p: &Self::Params, _tau: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// A model's parameters, by name: the one interface through which flags,
/// scenario files, grid axes, sweep lines and table columns reach them.
pub trait Named:
    Clone + Send + Sync + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned
{
    /// The value of parameter `name`.
    fn get(&self, name: &str) -> Result<f64>;
    /// Set parameter `name`, checking the value where the model has a rule.
    fn set(&mut self, name: &str, v: f64) -> Result<()>;
    /// Check every value.
    fn validate(&self) -> Result<()>;
    /// Every parameter's name in column order, for up to `harmonics`
    /// harmonics per family (models without harmonics ignore it).
    fn names(harmonics: usize) -> Vec<String>;
    /// Harmonics per family this case uses (1 for models without).
    fn harmonics(&self) -> usize {
        1
    }
}

/// A model with a fixed list of scalar parameters: its [`Named`]
/// interface follows from the list.
pub trait Fields:
    Clone + Send + Sync + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned
{
    /// The model's name.
    const MODEL: &'static str;
    /// Every parameter's name, ω first.
    const NAMES: &'static [&'static str];
    /// The parameters `--model` starts from.
    fn defaults() -> Self;
    /// The parameter `name`, if the model has it.
    fn field(&mut self, name: &str) -> Option<&mut f64>;
    /// Why a case cannot run, if it cannot.
    fn problem(&self) -> Option<(&'static str, f64, &'static str)>;
}

impl<P: Fields> Named for P {
    fn get(&self, name: &str) -> Result<f64> {
        self.clone()
            .field(name)
            .map(|v| *v)
            .ok_or_else(|| unknown::<Self>(name))
    }

    fn set(&mut self, name: &str, v: f64) -> Result<()> {
        *self.field(name).ok_or_else(|| unknown::<Self>(name))? = v;
        Ok(())
    }

    fn validate(&self) -> Result<()> {
        for &n in Self::NAMES {
            let v = self.get(n)?;
            if !v.is_finite() {
                return Err(Error::InvalidValue {
                    name: n.into(),
                    value: exact(v),
                    why: "parameters must be finite".into(),
                });
            }
        }
        match self.problem() {
            Some((name, v, why)) => Err(Error::InvalidValue {
                name: name.into(),
                value: exact(v),
                why: why.into(),
            }),
            None => Ok(()),
        }
    }

    fn names(_harmonics: usize) -> Vec<String> {
        Self::NAMES.iter().map(|s| s.to_string()).collect()
    }
}

fn unknown<P: Fields>(name: &str) -> Error {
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

/// The name of a model whose setup is only its name: serialized as the
/// scenario's `"model": "<name>"`.
macro_rules! model_tag {
    ($tag:ident, $name:literal) => {
        #[doc = concat!("The `model = \"", $name, "\"` of a scenario.")]
        #[derive(
            Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize,
        )]
        pub enum $tag {
            #[default]
            #[serde(rename = $name)]
            Tag,
        }
        /// The setup of this model in a scenario: its name.
        #[derive(
            Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize,
        )]
        pub struct Setup {
            pub model: $tag,
        }
    };
}
pub(crate) use model_tag;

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
