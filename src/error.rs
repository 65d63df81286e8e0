//! Errors: every bad input names its field and the allowed range.

/// Result type of the crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in clumpdem.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A value lies outside its allowed range.
    #[error("invalid `{field}` = {value}: allowed {range}")]
    OutOfRange {
        /// Name of the field as the user wrote it (config key or CLI flag).
        field: String,
        /// The offending value.
        value: String,
        /// The allowed range, in words.
        range: String,
    },
    /// Any other invalid input, with a message that says what and where.
    #[error("{0}")]
    Invalid(String),
    /// A simulation went unstable.
    #[error("simulation stopped at step {step}, body {body}: {cause}")]
    Blowup {
        /// Step number at which the problem was found.
        step: u64,
        /// Index of the offending body.
        body: usize,
        /// What was wrong.
        cause: String,
    },
    /// File system error: what the file is for, its path, and why it failed.
    #[error("{}", io_message(.role, .path, .error))]
    Io {
        /// What the file is for ("clump file", "repose config"); empty when not known.
        role: String,
        /// The path involved.
        path: String,
        /// The underlying error (shown once, in words: "not found", "permission denied").
        error: std::io::Error,
    },
}

/// "role path: reason", the reason in words for the common kinds (the OS text otherwise).
fn io_message(role: &str, path: &str, error: &std::io::Error) -> String {
    use std::io::ErrorKind as K;
    let reason = match error.kind() {
        K::NotFound => "not found".to_string(),
        K::PermissionDenied => "permission denied".to_string(),
        K::IsADirectory => "is a directory, not a file".to_string(),
        K::InvalidData => "not valid UTF-8 text".to_string(),
        _ => error.to_string(),
    };
    match role {
        "" => format!("{path}: {reason}"),
        _ => format!("{role} {path}: {reason}"),
    }
}

impl Error {
    /// An `Invalid` error from anything printable.
    pub fn invalid(msg: impl Into<String>) -> Self {
        Error::Invalid(msg.into())
    }
    /// An I/O error naming the path.
    pub fn io(path: impl AsRef<std::path::Path>, error: std::io::Error) -> Self {
        Error::file("", path, error)
    }
    /// An I/O error naming what the file is for and its path ("clump file /x.csv: not found").
    pub fn file(role: &str, path: impl AsRef<std::path::Path>, error: std::io::Error) -> Self {
        Error::Io {
            role: role.to_string(),
            path: path.as_ref().display().to_string(),
            error,
        }
    }
}

/// The name of field `name` under `path` as a config writes it (`path.name`; `name` alone at
/// the top level, where `path` is empty).
pub fn field(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// Check `lo <= value <= hi` (bounds inclusive as flagged); name `field` in the error.
pub fn check_range(
    field: &str,
    value: f64,
    lo: f64,
    hi: f64,
    lo_inclusive: bool,
    hi_inclusive: bool,
) -> Result<()> {
    let above = if lo_inclusive {
        value >= lo
    } else {
        value > lo
    };
    let below = if hi_inclusive {
        value <= hi
    } else {
        value < hi
    };
    if value.is_finite() && above && below {
        return Ok(());
    }
    let l = if lo_inclusive { '[' } else { '(' };
    let h = if hi_inclusive { ']' } else { ')' };
    let fmt = |x: f64| {
        if x.is_infinite() {
            if x > 0.0 {
                "inf".to_string()
            } else {
                "-inf".to_string()
            }
        } else {
            format!("{x}")
        }
    };
    Err(Error::OutOfRange {
        field: field.to_string(),
        value: format!("{value}"),
        range: format!("{l}{}, {}{h}", fmt(lo), fmt(hi)),
    })
}

/// Check that `value` is finite and strictly positive.
pub fn check_positive(field: &str, value: f64) -> Result<()> {
    check_range(field, value, 0.0, f64::INFINITY, false, false)
}

/// Check that `value` is finite and not negative.
pub fn check_non_negative(field: &str, value: f64) -> Result<()> {
    check_range(field, value, 0.0, f64::INFINITY, true, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_message_names_field_and_range() {
        let e = check_range("poisson_ratio", 0.7, -1.0, 0.5, false, false).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("poisson_ratio") && s.contains("(-1, 0.5)"),
            "{s}"
        );
        assert!(check_positive("radius", f64::NAN).is_err());
        assert!(check_non_negative("friction", 0.0).is_ok());
    }
}
