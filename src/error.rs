//! The library's error type: bad input, named so the user knows what to fix.
//!
//! A case that diverges or does not settle is *data* (a row with a status),
//! never an error; errors are for input that cannot be run at all and for
//! failures to write results.

use std::path::PathBuf;

/// Everything that stops gearscan before or while it writes results.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter name that the model does not have.
    #[error("unknown parameter `{name}`{hint}")]
    UnknownParameter { name: String, hint: String },
    /// A value outside what the model or the integrator accepts.
    #[error("invalid value for `{name}`: {value} ({why})")]
    InvalidValue {
        name: String,
        value: String,
        why: String,
    },
    /// Text that does not parse as what it should be.
    #[error("cannot parse `{name}` from `{text}`: {why}")]
    Parse {
        name: String,
        text: String,
        why: String,
    },
    /// A preset name that does not exist.
    #[error("unknown preset `{name}` (known: {known})")]
    UnknownPreset { name: String, known: String },
    /// An output directory that gearscan must not write into.
    #[error("output directory {path} {why}")]
    OutputDir { path: PathBuf, why: String },
    /// A scenario file that cannot be read or understood.
    #[error("scenario {path}: {why}")]
    Scenario { path: PathBuf, why: String },
    /// The work asked for is too large to be meant.
    #[error("{what} is {size}, above the limit of {limit}; pass --force if you mean it")]
    TooLarge {
        what: String,
        size: usize,
        limit: usize,
    },
    /// Writing a result failed.
    #[error("writing {path}: {why}")]
    Write { path: PathBuf, why: String },
    /// Work too large to be held in memory, with `--force` or without.
    #[error("{what} is {size}, above the limit of {limit} ({why})")]
    Limit {
        what: String,
        size: usize,
        limit: usize,
        why: String,
    },
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `v` as a message shows it: the shortest text that reads back as `v`, in
/// exponent form beyond 1e16 or below 1e-5 (`1e300`, not 301 digits).
/// Every digit stays, so a message names the value the user gave; figure
/// labels round instead (`plot::num`).
pub fn exact(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-5..1e16).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// `text` with every control character (newline, carriage return, escape,
/// …) written as an escape (`\n`, `\u{1b}`), so that a name or path a user
/// gave cannot split a one-line message or drive the terminal.
pub fn escape_controls(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return text.into();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect::<String>()
        .into()
}

/// The closest name in `known` to `name`, as a hint for a typo.
pub fn nearest<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> String {
    let best = known
        .into_iter()
        .map(|k| (edit_distance(name, k), k))
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, k)) if d <= 3.max(name.len() / 3) => format!(" (did you mean `{k}`?)"),
        _ => String::new(),
    }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    #[test]
    fn nearest_names_a_typo() {
        assert_eq!(
            super::nearest("k_a", ["k_a1", "xi"]),
            " (did you mean `k_a1`?)"
        );
        assert_eq!(super::nearest("zzzzzzzz", ["xi"]), "");
    }

    #[test]
    fn numbers_are_exact_and_short() {
        use super::exact;
        assert_eq!(exact(1e300), "1e300");
        assert_eq!(exact(1e-20), "1e-20");
        assert_eq!(exact(-2.5e-7), "-2.5e-7");
        assert_eq!(exact(0.5), "0.5");
        assert_eq!(exact(3.0), "3");
        assert_eq!(exact(0.0), "0");
        assert_eq!(exact(f64::NAN), "NaN");
        for v in [1e300, 1e-20, -2.5e-7, 0.1, 123.456] {
            assert_eq!(exact(v).parse::<f64>().unwrap(), v);
        }
    }

    #[test]
    fn control_characters_are_escaped() {
        assert_eq!(super::escape_controls("plain ω"), "plain ω");
        assert_eq!(super::escape_controls("a\nb\u{1b}[31m"), "a\\nb\\u{1b}[31m");
    }
}
