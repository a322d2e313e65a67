//! One spelling for each of the engine's choices (method, scaling, loss,
//! criterion, reduction rule): `Display` writes it and `FromStr` reads it, for
//! the CLI, the URL state and the JSON API alike.

/// An enum of the engine whose variants have a short lowercase name.
pub trait Named: Copy + PartialEq + 'static {
    /// What the choice is, for messages ("scaling").
    const WHAT: &'static str;
    /// Every variant, in the order they are offered.
    fn all() -> &'static [Self];
    fn name(self) -> &'static str;
    /// How the app's widgets show it (the name, unless the type has a label).
    fn label(self) -> &'static str {
        self.name()
    }
}

/// The names a choice accepts: `"none, column or extremal"`.
pub fn expected<T: Named>() -> String {
    let names: Vec<&str> = T::all().iter().map(|v| v.name()).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

/// ``"unknown scaling `x`: expected none, column or extremal"``.
pub fn unknown<T: Named>(s: &str) -> String {
    format!("unknown {} `{s}`: expected {}", T::WHAT, expected::<T>())
}

/// Reads a name; `-` and `_` are the same letter, so `null-vector` (the CLI's
/// spelling since its first release) reads as `null_vector`.
pub fn parse<T: Named>(s: &str) -> Result<T, String> {
    let s = s.trim();
    T::all().iter().copied().find(|v| v.name() == s || v.name().replace('_', "-") == s).ok_or_else(|| unknown::<T>(s))
}

/// Implements `Named`, `Display` and `FromStr` from the enum's own `ALL` and
/// `name` (and its `label`, when the third argument says so).
macro_rules! named {
    ($t:ty, $what:literal, label) => {
        $crate::names::named!(@impl $t, $what, |v: $t| <$t>::label(v));
    };
    ($t:ty, $what:literal) => {
        $crate::names::named!(@impl $t, $what, |v: $t| <$t>::name(v));
    };
    (@impl $t:ty, $what:literal, $label:expr) => {
        impl $crate::names::Named for $t {
            const WHAT: &'static str = $what;
            fn all() -> &'static [Self] {
                &<$t>::ALL
            }
            fn name(self) -> &'static str {
                <$t>::name(self)
            }
            fn label(self) -> &'static str {
                ($label)(self)
            }
        }
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(<$t>::name(*self))
            }
        }
        impl std::str::FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                $crate::names::parse(s)
            }
        }
    };
}
pub(crate) use named;

#[cfg(test)]
mod tests {
    use crate::calibration::{Criterion, Loss, Method, ReductionRule, Scaling};

    fn round_trip<T: super::Named + std::fmt::Display + std::str::FromStr<Err = String> + std::fmt::Debug>() {
        for &v in T::all() {
            assert_eq!(v.to_string().parse::<T>(), Ok(v));
        }
        let e = "nonsense".parse::<T>().unwrap_err();
        assert!(e.starts_with(&format!("unknown {} `nonsense`: expected ", T::WHAT)), "{e}");
    }

    #[test]
    fn every_choice_reads_back_what_it_writes() {
        round_trip::<Method>();
        round_trip::<Scaling>();
        round_trip::<Loss>();
        round_trip::<Criterion>();
        round_trip::<ReductionRule>();
        assert_eq!("null-vector".parse::<ReductionRule>(), Ok(ReductionRule::NullVector));
        assert_eq!(" lm ".parse::<Method>(), Ok(Method::LevenbergMarquardt));
        assert_eq!(
            "Extremal".parse::<Scaling>().unwrap_err(),
            "unknown scaling `Extremal`: expected none, column or extremal"
        );
    }
}
