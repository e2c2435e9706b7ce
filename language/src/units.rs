//! Units of the language and their conversion to SI. A literal is converted once, after its
//! dimension has been checked against what the context expects.

/// A physical dimension a literal can carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    Length,
    Angle,
    Time,
    /// A fraction written in percent.
    Percent,
    Speed,
    TurnRate,
}

impl Dim {
    /// "a length", "an angle", … for messages.
    pub fn article_name(self) -> &'static str {
        match self {
            Dim::Length => "a length",
            Dim::Angle => "an angle",
            Dim::Time => "a duration",
            Dim::Percent => "a percentage",
            Dim::Speed => "a speed",
            Dim::TurnRate => "a turn rate",
        }
    }

    /// The unit suggested for a bare number.
    pub fn default_unit(self) -> &'static str {
        match self {
            Dim::Length => "m",
            Dim::Angle => "deg",
            Dim::Time => "s",
            Dim::Percent => "%",
            Dim::Speed => "m/s",
            Dim::TurnRate => "deg/s",
        }
    }
}

/// Every unit: name, dimension, factor to SI (m, rad, s, fraction, m/s, rad/s).
pub const UNITS: &[(&str, Dim, f64)] = &[
    ("m", Dim::Length, 1.0),
    ("cm", Dim::Length, 0.01),
    ("mm", Dim::Length, 0.001),
    ("deg", Dim::Angle, std::f64::consts::PI / 180.0),
    ("rad", Dim::Angle, 1.0),
    ("s", Dim::Time, 1.0),
    ("ms", Dim::Time, 0.001),
    ("%", Dim::Percent, 0.01),
    ("m/s", Dim::Speed, 1.0),
    ("cm/s", Dim::Speed, 0.01),
    ("deg/s", Dim::TurnRate, std::f64::consts::PI / 180.0),
    ("rad/s", Dim::TurnRate, 1.0),
];

/// Long spellings people type, mapped to the unit the language uses.
const ALIASES: &[(&str, &str)] = &[
    ("meter", "m"),
    ("meters", "m"),
    ("metre", "m"),
    ("metres", "m"),
    ("centimeters", "cm"),
    ("millimeters", "mm"),
    ("degree", "deg"),
    ("degrees", "deg"),
    ("radian", "rad"),
    ("radians", "rad"),
    ("sec", "s"),
    ("secs", "s"),
    ("second", "s"),
    ("seconds", "s"),
    ("msec", "ms"),
    ("percent", "%"),
];

/// Look a unit up by name.
pub fn lookup(name: &str) -> Option<(Dim, f64)> {
    UNITS.iter().find(|(n, _, _)| *n == name).map(|(_, d, f)| (*d, *f))
}

/// A suggestion for an unknown unit word.
pub fn suggest(name: &str) -> Option<&'static str> {
    let lower = name.to_lowercase();
    if let Some((_, to)) = ALIASES.iter().find(|(a, _)| *a == lower) {
        return Some(to);
    }
    if let Some((n, _, _)) = UNITS.iter().find(|(n, _, _)| *n == lower) {
        return Some(n);
    }
    crate::suggest::closest(name, UNITS.iter().map(|(n, _, _)| *n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_to_si() {
        assert_eq!(lookup("cm"), Some((Dim::Length, 0.01)));
        let (d, f) = lookup("deg").unwrap();
        assert_eq!(d, Dim::Angle);
        assert!((90.0 * f - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(lookup("ms").map(|x| x.1), Some(0.001));
        assert_eq!(lookup("ft"), None);
    }

    #[test]
    fn suggestions() {
        assert_eq!(suggest("meters"), Some("m"));
        assert_eq!(suggest("CM"), Some("cm"));
        assert_eq!(suggest("dег"), None);
        assert_eq!(suggest("degs"), Some("deg"));
    }
}
