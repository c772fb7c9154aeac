//! Knob tables: every numeric setting of a config with its valid range and a one-line
//! description, in one place. A config's `validate` checks its table, the page builds its form
//! from it (through wasm) and the CLI generates its flags' help from it, so a range is written
//! once. Shared by the environment (physics settings), the networks' configs and the learners,
//! hence at the crate root.

use serde::Serialize;
use serde_json::Value;

/// One numeric knob of a config: its JSON field, valid range and a one-line description.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Knob {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    pub min_inclusive: bool,
    pub max_inclusive: bool,
    /// Whole numbers only.
    pub integer: bool,
    /// May be absent (`null`: e.g. no critic gradient clip).
    pub optional: bool,
    /// A list of `len.0 ..= len.1` such numbers (network widths) instead of one.
    pub len: Option<(usize, usize)>,
    pub doc: &'static str,
    /// What to expect if you raise it (empty: not said): the page's hover and focus help, the
    /// CLI's `--help` and `config --knobs` show the same words.
    pub raise: &'static str,
}

impl Knob {
    pub const fn real(
        name: &'static str,
        min: f64,
        max: f64,
        min_inclusive: bool,
        max_inclusive: bool,
        doc: &'static str,
    ) -> Self {
        Self {
            name,
            min,
            max,
            min_inclusive,
            max_inclusive,
            integer: false,
            optional: false,
            len: None,
            doc,
            raise: "",
        }
    }

    pub const fn int(name: &'static str, min: f64, max: f64, doc: &'static str) -> Self {
        Self { integer: true, ..Self::real(name, min, max, true, true, doc) }
    }

    pub const fn optional(self) -> Self {
        Self { optional: true, ..self }
    }

    /// What to expect if you raise it.
    pub const fn raise(self, raise: &'static str) -> Self {
        Self { raise, ..self }
    }

    /// A list of between `min_len` and `max_len` values, each in the knob's range.
    pub const fn list(self, min_len: usize, max_len: usize) -> Self {
        Self { len: Some((min_len, max_len)), ..self }
    }

    /// The range as text: `[0, 1]`, `(0, 1]`, or `1 to 64` for whole numbers.
    pub fn range_text(&self) -> String {
        if self.integer {
            return format!("{} to {}", self.min, self.max);
        }
        let (l, r) = (if self.min_inclusive { '[' } else { '(' }, if self.max_inclusive { ']' } else { ')' });
        format!("{l}{}, {}{r}", self.min, self.max)
    }

    /// Checks one value; `what` names it in the message (the knob's name, maybe with a prefix).
    pub fn check_value(&self, what: &str, v: f64) -> Result<(), String> {
        check_range(what, v, self.min, self.max, self.min_inclusive, self.max_inclusive)?;
        if self.integer && v.fract() != 0.0 {
            return Err(format!("{what} must be a whole number, got {v}"));
        }
        Ok(())
    }
}

/// Checks every knob of a serialised config. A NaN or infinity serialises as `null`, so `null`
/// (or absence) is accepted only for optional knobs. `prefix` names a nested config in messages (`actor`
/// gives `actor.head_gain must be …`); empty for a top-level one.
pub fn check_knobs(prefix: &str, knobs: &[Knob], config: &impl Serialize) -> Result<(), String> {
    let v = serde_json::to_value(config).map_err(|e| e.to_string())?;
    for k in knobs {
        let what = if prefix.is_empty() { k.name.to_string() } else { format!("{prefix}.{}", k.name) };
        let number = |x: &Value| x.as_f64().ok_or_else(|| format!("{what} must be a finite number"));
        match (v.get(k.name), k.len) {
            (Some(Value::Null) | None, _) if k.optional => {}
            (Some(Value::Array(xs)), Some((lo, hi))) => {
                if xs.len() < lo || xs.len() > hi {
                    return Err(format!("{what}: need {lo} to {hi} values, got {}", xs.len()));
                }
                for x in xs {
                    k.check_value(&what, number(x)?)?;
                }
            }
            (Some(x), None) => k.check_value(&what, number(x)?)?,
            (Some(_), Some(_)) => return Err(format!("{what} must be a list of numbers")),
            (None, _) => return Err(format!("{what} is missing")),
        }
    }
    Ok(())
}

/// `name` must lie in [lo, hi] (ends open unless `lo_closed` / `hi_closed`) and be finite.
pub fn check_range(name: &str, v: f64, lo: f64, hi: f64, lo_closed: bool, hi_closed: bool) -> Result<(), String> {
    let ok = v.is_finite() && (if lo_closed { v >= lo } else { v > lo }) && (if hi_closed { v <= hi } else { v < hi });
    if ok {
        Ok(())
    } else {
        let (l, r) = (if lo_closed { '[' } else { '(' }, if hi_closed { ']' } else { ')' });
        Err(format!("{name} must be in {l}{lo}, {hi}{r}, got {v}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    const TABLE: &[Knob] = &[
        Knob::real("rate", 0.0, 1.0, false, true, ""),
        Knob::int("count", 1.0, 64.0, ""),
        Knob::real("clip", 0.0, 10.0, false, true, "").optional(),
        Knob::int("widths", 1.0, 1024.0, "").list(1, 4),
    ];

    #[test]
    fn a_table_checks_ranges_whole_numbers_optional_values_and_lists_naming_the_field() {
        let ok = json!({ "rate": 1.0, "count": 64, "clip": null, "widths": [1, 1024] });
        assert_eq!(check_knobs("", TABLE, &ok), Ok(()));
        let bad = |patch: Value, msg: &str| {
            let mut v = ok.clone();
            v.as_object_mut().unwrap().extend(patch.as_object().unwrap().clone());
            assert_eq!(check_knobs("net", TABLE, &v).unwrap_err(), msg, "{patch}");
        };
        bad(json!({ "rate": 0.0 }), "net.rate must be in (0, 1], got 0");
        bad(json!({ "count": 2.5 }), "net.count must be a whole number, got 2.5");
        bad(json!({ "count": null }), "net.count must be a finite number");
        bad(json!({ "widths": [] }), "net.widths: need 1 to 4 values, got 0");
        bad(json!({ "widths": [8, 0] }), "net.widths must be in [1, 1024], got 0");
        bad(json!({ "widths": 8 }), "net.widths must be a list of numbers");
        assert_eq!(check_knobs("", TABLE, &json!({})).unwrap_err(), "rate is missing");
        assert_eq!(TABLE[0].range_text(), "(0, 1]");
        assert_eq!(TABLE[1].range_text(), "1 to 64");
    }
}
