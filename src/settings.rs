//! The one error type for settings: every `Settings` struct of the library has a `validate()`
//! that owns its rules and reports the first broken one as a [`SettingsError`]. The command line,
//! the WebAssembly options and the Rust API all go through those methods (via
//! [`crate::nav::NavSettings::validate`]), so one value is accepted or refused everywhere with the
//! same message.

/// A setting outside its valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("setting {name} = {value}: {rule}")]
pub struct SettingsError {
    /// Path of the setting, e.g. `stride.step_length_m`.
    pub name: String,
    /// The refused value, as given.
    pub value: String,
    /// The rule it breaks, e.g. `must be in (0, 3] m`.
    pub rule: &'static str,
}

impl SettingsError {
    /// An error for setting `name` with `value` breaking `rule`.
    pub fn new(name: impl Into<String>, value: impl std::fmt::Display, rule: &'static str) -> Self {
        Self { name: name.into(), value: value.to_string(), rule }
    }

    /// The same error with `prefix.` in front of its name (a stage's error seen from the method).
    pub fn within(mut self, prefix: &str) -> Self {
        self.name = format!("{prefix}.{}", self.name);
        self
    }
}

/// A name that is not one of a choice's values (`"stilts"` for a stride model).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} '{given}' (expected {expected})")]
pub struct UnknownName {
    /// What was being named, e.g. `stride model`.
    pub what: &'static str,
    /// The name given (trimmed, lower case).
    pub given: String,
    /// The valid names, e.g. `fixed, pendulum or weinberg`.
    pub expected: &'static str,
}

/// `Ok` when `value` is finite and in `[lo, hi]`, else the error for `name`.
pub fn check_range(name: &str, value: f64, lo: f64, hi: f64, rule: &'static str) -> Result<(), SettingsError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(SettingsError::new(name, value, rule))
    }
}

/// `Ok` when `value` is finite and `lo < value <= hi`, else the error for `name`.
pub fn check_open_closed(name: &str, value: f64, lo: f64, hi: f64, rule: &'static str) -> Result<(), SettingsError> {
    if value.is_finite() && value > lo && value <= hi {
        Ok(())
    } else {
        Err(SettingsError::new(name, value, rule))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_setting_the_value_and_the_rule() {
        let e = check_open_closed("step_length_m", -1.0, 0.0, 3.0, "must be in (0, 3] m").unwrap_err().within("stride");
        assert_eq!(e.to_string(), "setting stride.step_length_m = -1: must be in (0, 3] m");
        assert!(check_open_closed("x", f64::NAN, 0.0, 1.0, "r").is_err());
        assert!(check_range("x", 0.0, 0.0, 1.0, "r").is_ok());
        assert!(check_range("x", f64::INFINITY, 0.0, f64::INFINITY, "r").is_err());
    }
}
