//! Every setting a user can give, declared once: its key, default, range,
//! unit and help. The tables sit next to their engine types (the solver's
//! options, the noise model, the simulation, Monte Carlo, the hold-out and
//! the outliers), and every front door reads them: clap's flags (`--key`
//! with `-` for `_`), the JS API's JSON, the link state, an exercise's
//! setup lines and the app's widgets. So a value is accepted or refused the
//! same way, with the same message, wherever it is typed.

/// What values a setting takes.
#[derive(Debug, Clone, Copy)]
pub enum Range {
    /// A finite number from `min` to `max`; an open end excludes its bound.
    Number { min: f64, min_open: bool, max: f64, max_open: bool },
    /// A whole number from `min` to `max`.
    Count { min: u64, max: u64 },
    /// One of the names of an engine choice (`crate::names::Named`).
    Choice(fn() -> Vec<&'static str>),
}

/// A setting's default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DefaultValue {
    Number(f64),
    Count(u64),
    Name(&'static str),
    /// Not set unless given (the help says what happens then).
    Unset,
}

/// A value read for a setting: a whole number kept exact (a seed may need
/// all 64 bits), or a number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Number(f64),
    Count(u64),
}

impl Value {
    pub fn number(self) -> f64 {
        match self {
            Value::Number(x) => x,
            Value::Count(n) => n as f64,
        }
    }

    pub fn count(self) -> u64 {
        match self {
            Value::Count(n) => n,
            Value::Number(x) => x as u64,
        }
    }
}

#[derive(Debug)]
pub struct Setting {
    /// The key of the JSON, the link and a setup.
    pub key: &'static str,
    /// The command line's flag, without `--` (kept from before the tables: `max-iter`).
    pub flag: &'static str,
    pub default: DefaultValue,
    pub range: Range,
    /// "mm", "rad", "Hz", or "" for a pure number.
    pub unit: &'static str,
    pub help: &'static str,
}

/// A number from `min` (inclusive) up, finite.
pub const fn at_least(min: f64) -> Range {
    Range::Number { min, min_open: false, max: f64::INFINITY, max_open: true }
}

/// A finite number above `min`.
pub const fn above(min: f64) -> Range {
    Range::Number { min, min_open: true, max: f64::INFINITY, max_open: true }
}

/// The names of a `Named` choice, for `Range::Choice`.
pub fn names<T: crate::names::Named>() -> Vec<&'static str> {
    T::all().iter().map(|v| v.name()).collect()
}

impl Range {
    /// In words: "a number > 0", "a fraction in [0, 1)", "a whole number from 1 to 100000".
    pub fn describe(&self) -> String {
        match *self {
            Range::Number { min, min_open, max, .. } if max.is_infinite() => {
                format!("a number {} {min}", if min_open { ">" } else { ">=" })
            }
            Range::Number { min, min_open, max, max_open } => format!(
                "a number in {}{min}, {max}{}",
                if min_open { "(" } else { "[" },
                if max_open { ")" } else { "]" }
            ),
            Range::Count { min, max } => format!("a whole number from {min} to {max}"),
            Range::Choice(names) => {
                let n = names();
                match n.split_last() {
                    Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                    _ => n.join(""),
                }
            }
        }
    }

    fn holds(&self, x: f64) -> bool {
        match *self {
            Range::Number { min, min_open, max, max_open } => {
                x.is_finite()
                    && if min_open { x > min } else { x >= min }
                    && if max_open { x < max || max.is_infinite() } else { x <= max }
            }
            Range::Count { min, max } => x.fract() == 0.0 && x >= min as f64 && x <= max as f64,
            Range::Choice(_) => false,
        }
    }
}

impl Setting {
    /// The one message of a refused value, whatever door it came in by.
    pub fn refusal(&self, value: &str) -> String {
        let unit = if self.unit.is_empty() { String::new() } else { format!(" ({})", self.unit) };
        format!("`{}` must be {}{unit}, not {value}", self.key, self.range.describe())
    }

    /// A number within the range, or the refusal.
    pub fn check(&self, x: f64) -> Result<f64, String> {
        if self.range.holds(x) {
            Ok(x)
        } else {
            Err(self.refusal(&format!("`{x}`")))
        }
    }

    /// A number (or whole number) from text: the CLI, the link, a setup.
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        if let Range::Count { .. } = self.range {
            return self.parse_count(text).map(|n| n as f64);
        }
        match text.trim().parse::<f64>() {
            Ok(x) if self.range.holds(x) => Ok(x),
            _ => Err(self.refusal(&format!("`{}`", text.trim()))),
        }
    }

    /// A whole number from text, exactly (a seed may need all 64 bits).
    pub fn parse_count(&self, text: &str) -> Result<u64, String> {
        let refused = || self.refusal(&format!("`{}`", text.trim()));
        match (self.range, text.trim().parse::<u64>()) {
            (Range::Count { min, max }, Ok(n)) if (min..=max).contains(&n) => Ok(n),
            _ => Err(refused()),
        }
    }

    /// A choice from text: one of its names, or the refusal.
    pub fn parse_choice<T: std::str::FromStr>(&self, text: &str) -> Result<T, String> {
        text.trim().parse::<T>().map_err(|_| self.refusal(&format!("`{}`", text.trim())))
    }

    /// A number from JSON (the JS API); text is refused as the command line refuses it.
    pub fn from_json(&self, v: &serde_json::Value) -> Result<f64, String> {
        match v {
            serde_json::Value::Number(_) if matches!(self.range, Range::Count { .. }) => {
                self.count_from_json(v).map(|k| k as f64)
            }
            serde_json::Value::Number(n) => self.check(n.as_f64().unwrap_or(f64::NAN)),
            serde_json::Value::String(s) => Err(self.refusal(&format!("`{s}`"))),
            other => Err(self.refusal(&format!("`{other}`"))),
        }
    }

    /// A whole number from JSON, exactly (a seed may need all 64 bits).
    pub fn count_from_json(&self, v: &serde_json::Value) -> Result<u64, String> {
        match v {
            serde_json::Value::Number(n) => match n.as_u64() {
                Some(k) => self.parse_count(&k.to_string()),
                None => Err(self.refusal(&format!("`{}`", n.as_f64().unwrap_or(f64::NAN)))),
            },
            serde_json::Value::String(s) => Err(self.refusal(&format!("`{s}`"))),
            other => Err(self.refusal(&format!("`{other}`"))),
        }
    }

    /// Whether the setting is a whole number (its value is read with `parse_count`).
    pub fn is_count(&self) -> bool {
        matches!(self.range, Range::Count { .. })
    }

    /// The value of text, a whole number exactly.
    pub fn read(&self, text: &str) -> Result<Value, String> {
        if self.is_count() {
            self.parse_count(text).map(Value::Count)
        } else {
            self.parse(text).map(Value::Number)
        }
    }

    /// The value of JSON, a whole number exactly.
    pub fn read_json(&self, v: &serde_json::Value) -> Result<Value, String> {
        if self.is_count() {
            self.count_from_json(v).map(Value::Count)
        } else {
            self.from_json(v).map(Value::Number)
        }
    }

    /// A choice from JSON: a string naming it.
    pub fn choice_from_json<T: std::str::FromStr>(&self, v: &serde_json::Value) -> Result<T, String> {
        match v.as_str() {
            Some(s) => self.parse_choice(s),
            None => Err(self.refusal(&format!("`{v}`"))),
        }
    }

    /// The default as a number (0 when it has none).
    pub const fn number(&self) -> f64 {
        match self.default {
            DefaultValue::Number(x) => x,
            DefaultValue::Count(n) => n as f64,
            _ => 0.0,
        }
    }

    /// The default as a whole number (0 when it has none).
    pub const fn count(&self) -> u64 {
        match self.default {
            DefaultValue::Count(n) => n,
            _ => 0,
        }
    }

    /// The range a widget may offer: open ends stepped in, an infinite one capped at `cap`.
    pub fn widget_range(&self, cap: f64) -> std::ops::RangeInclusive<f64> {
        match self.range {
            Range::Number { min, min_open, max, max_open } => {
                let lo = if min_open { min + 1e-6 } else { min };
                let hi = if max.is_infinite() {
                    cap
                } else if max_open {
                    max - 1e-2
                } else {
                    max
                };
                lo..=hi
            }
            Range::Count { min, max } => min as f64..=max as f64,
            Range::Choice(_) => 0.0..=0.0,
        }
    }

    /// The default in words, for tables and the README.
    pub fn default_text(&self) -> String {
        match self.default {
            DefaultValue::Number(x) => x.to_string(),
            DefaultValue::Count(n) => n.to_string(),
            DefaultValue::Name(s) => s.to_string(),
            DefaultValue::Unset => "unset".into(),
        }
    }
}

/// Finds a setting of a table by key.
pub fn find<'a>(table: &[&'a Setting], key: &str) -> Option<&'a Setting> {
    table.iter().copied().find(|s| s.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Setting = Setting {
        key: "cost_tolerance",
        flag: "cost-tol",
        default: DefaultValue::Number(1e-6),
        range: above(0.0),
        unit: "",
        help: "h",
    };

    #[test]
    fn one_message_for_every_door() {
        assert_eq!(S.parse("1e-3"), Ok(1e-3));
        let text = S.parse("-1").unwrap_err();
        assert_eq!(text, "`cost_tolerance` must be a number > 0, not `-1`");
        assert_eq!(S.check(-1.0).unwrap_err(), text, "the same message from a number as from text");
        assert!(S.parse("NaN").is_err() && S.check(f64::INFINITY).is_err());
        assert!(S.from_json(&serde_json::json!("x")).is_err());
        let frac = Setting { range: Range::Number { min: 0.0, min_open: false, max: 1.0, max_open: true }, ..S };
        assert!(frac.check(0.0).is_ok() && frac.check(1.0).is_err());
        assert_eq!(frac.range.describe(), "a number in [0, 1)");
        let count = Setting { range: Range::Count { min: 1, max: 10 }, ..S };
        assert!(count.parse("2.5").is_err() && count.parse("10").is_ok() && count.parse("11").is_err());
    }
}
