//! The one error type of the core.
//!
//! `InvalidInput` is a caller mistake (a parameter outside its valid range) and always names the
//! parameter, the value received and the valid range. The other variants are failures of a
//! computation on valid input: they say how far the computation got.

use thiserror::Error;

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in the core.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A parameter outside its valid range.
    #[error("invalid {param}: got {value}, expected {expected}")]
    InvalidInput {
        /// Name of the parameter as the user knows it.
        param: String,
        /// The value received, formatted for the message.
        value: String,
        /// The valid range, in words.
        expected: String,
    },
    /// An iterative solver stopped at its iteration limit.
    #[error("{solver} did not converge in {iterations} iterations (residual {residual:.3e}, tolerance {tol:.3e})")]
    NotConverged {
        /// Which solver.
        solver: String,
        /// Iterations performed.
        iterations: usize,
        /// Residual reached.
        residual: f64,
        /// Tolerance asked for.
        tol: f64,
    },
    /// The contact area reaches the border of the potential contact area.
    #[error("potential contact area too small: {detail}")]
    PcaTooSmall {
        /// Where the contact touched the border.
        detail: String,
    },
    /// The contact between wheel and rail or the time integration failed.
    #[error("integration failed at t = {time:.6e} s: {detail}")]
    Integration {
        /// Time reached.
        time: f64,
        /// What went wrong.
        detail: String,
    },
    /// Parallel work stopped on request ([`crate::cancel::Cancel`]) before it was done.
    #[error("{work} interrupted")]
    Interrupted {
        /// The work that stopped.
        work: String,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(
        param: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        // A float's `Display` never uses an exponent: 1e-16 would print as 0.0000000000000001
        // and 1e300 with 301 digits. Long numbers are written in exponent form instead.
        let value = value.to_string();
        let value = match value.parse::<f64>() {
            Ok(v) if value.len() > 16 => format!("{v:e}"),
            _ => value,
        };
        Error::InvalidInput {
            param: param.into(),
            value,
            expected: expected.into(),
        }
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn check_positive(param: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(param, value, "a finite number > 0"))
    }
}

/// Checks that `value` is finite and not negative.
pub fn check_non_negative(param: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(param, value, "a finite number >= 0"))
    }
}

/// Checks that every entry of `values` is finite; names the first bad index.
pub fn check_finite_slice(param: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            format!("{param}[{i}]"),
            values[i],
            "finite values (no NaN or infinity)",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_parameter_and_range() {
        let e = check_positive("force", -1.0).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("force") && msg.contains("-1") && msg.contains("> 0"),
            "{msg}"
        );
        assert!(check_positive("force", f64::NAN).is_err());
        assert!(check_non_negative("x", 0.0).is_ok());
        let e = check_finite_slice("gap", &[0.0, f64::INFINITY]).unwrap_err();
        assert!(e.to_string().contains("gap[1]"));
    }

    #[test]
    fn tiny_and_huge_values_are_written_with_an_exponent() {
        let msg = |v: f64| {
            check_positive("tol", v)
                .map(|_| ())
                .unwrap_err()
                .to_string()
        };
        assert!(msg(-1e-16).contains("got -1e-16,"), "{}", msg(-1e-16));
        assert!(msg(-1e300).contains("got -1e300,"), "{}", msg(-1e300));
        // Ordinary numbers keep their plain form.
        assert!(msg(-0.25).contains("got -0.25,"), "{}", msg(-0.25));
        assert!(msg(-123456.5).contains("got -123456.5,"));
    }
}
