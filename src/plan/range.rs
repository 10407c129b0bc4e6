//! Leaf types of a plan: a range of values, a named axis, a sweep
//! direction. They depend on nothing but the error type.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, exact};

/// `start:stop:count` (count points, both ends included) or a single value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub start: f64,
    pub stop: f64,
    pub count: usize,
}

impl Range {
    /// A one-point range.
    pub fn single(v: f64) -> Self {
        Range {
            start: v,
            stop: v,
            count: 1,
        }
    }

    /// Parse `start:stop:count` or a single number, for parameter `name`.
    pub fn parse(name: &str, text: &str) -> Result<Self> {
        let err = |why: &str| Error::Parse {
            name: name.into(),
            text: text.into(),
            why: why.into(),
        };
        let num = |s: &str| -> Result<f64> {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|_| err(&format!("`{s}` is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err("values must be finite"))
            }
        };
        let parts: Vec<&str> = text.split(':').collect();
        let r = match parts[..] {
            [v] => Range::single(num(v)?),
            [a, b, n] => Range {
                start: num(a)?,
                stop: num(b)?,
                count: n
                    .trim()
                    .parse()
                    .map_err(|_| err("the count must be a whole number"))?,
            },
            _ => return Err(err("expected start:stop:count or a single value")),
        };
        r.check(name)?;
        Ok(r)
    }

    /// Check the range's shape (not the values' meaning).
    pub fn check(&self, name: &str) -> Result<()> {
        let err = |why: String| Error::InvalidValue {
            name: name.into(),
            value: format!("{}:{}:{}", exact(self.start), exact(self.stop), self.count),
            why,
        };
        if !(self.start.is_finite() && self.stop.is_finite()) {
            return Err(err("values must be finite".into()));
        }
        if self.count == 0 {
            return Err(err("a range needs at least one point".into()));
        }
        if self.start > self.stop {
            return Err(err("start must not exceed stop".into()));
        }
        if self.count == 1 && self.start != self.stop {
            return Err(err(
                "one point needs start = stop (or give a single value)".into()
            ));
        }
        Ok(())
    }

    /// The points, evenly spaced, both ends exact.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }

    /// Point `i` of [`Range::values`], without building the others.
    pub fn value(&self, i: usize) -> f64 {
        if self.count == 1 {
            self.start
        } else if i + 1 == self.count {
            self.stop
        } else {
            self.start + (self.stop - self.start) / (self.count - 1) as f64 * i as f64
        }
    }
}

/// One axis of a grid: a parameter name and its range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub name: String,
    pub range: Range,
}

/// Which way ω is swept along a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Up,
    Down,
    Both,
}

impl std::str::FromStr for Direction {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "up" => Ok(Direction::Up),
            "down" => Ok(Direction::Down),
            "both" => Ok(Direction::Both),
            _ => Err(Error::Parse {
                name: "direction".into(),
                text: s.into(),
                why: "expected up, down or both".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_and_refuse_nonsense() {
        let r = Range::parse("omega", "0.1:0.5:5").unwrap();
        assert_eq!(r.values(), vec![0.1, 0.2, 0.30000000000000004, 0.4, 0.5]);
        assert_eq!(Range::parse("omega", "0.7").unwrap().values(), vec![0.7]);
        for bad in [
            "", "a:b:c", "1:0:3", "0:1:0", "0:1:1", "nan", "0:inf:3", "1:2", "0:1:-3", "0:1:2.5",
        ] {
            assert!(Range::parse("omega", bad).is_err(), "{bad}");
        }
    }
}
