//! The TOML writer of the scenario layer: one table at a time, one key per
//! line, the reverse of [`TableReader`](super::reader::TableReader).
//!
//! A value is written so that the reader reads it back bit for bit: a float
//! in Rust's shortest round-trip spelling (`{:?}`: `0.1`, `1e-5`, `462.0`)
//! with TOML's `inf`, `-inf` and `nan`; an integer in decimal; a string as a
//! TOML basic string (`"`, `\` and control characters escaped). A key whose
//! value is `None` is left out, so that the reader gives it its default.

use super::reader::Choice;
use std::fmt::Write as _;

/// A value of one key, as TOML text (`None`: the key is left out).
pub(crate) trait TomlValue {
    /// The TOML spelling, or `None` to leave the key out.
    fn toml(&self) -> Option<String>;
}

/// A float as TOML: the shortest spelling that parses back to the same bits.
pub(crate) fn float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:?}")
    }
}

/// A string as a TOML basic string.
pub(crate) fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

impl TomlValue for f64 {
    fn toml(&self) -> Option<String> {
        Some(float(*self))
    }
}

macro_rules! integer_value {
    ($($t:ty),+) => { $(
        impl TomlValue for $t {
            fn toml(&self) -> Option<String> {
                Some(self.to_string())
            }
        }
    )+ };
}
integer_value!(u64, u32, usize);

impl TomlValue for bool {
    fn toml(&self) -> Option<String> {
        Some(self.to_string())
    }
}

impl TomlValue for str {
    fn toml(&self) -> Option<String> {
        Some(string(self))
    }
}

impl TomlValue for String {
    fn toml(&self) -> Option<String> {
        Some(string(self))
    }
}

impl<T: TomlValue> TomlValue for [T] {
    fn toml(&self) -> Option<String> {
        let items: Vec<String> = self.iter().filter_map(TomlValue::toml).collect();
        Some(format!("[{}]", items.join(", ")))
    }
}

impl<T: TomlValue> TomlValue for Vec<T> {
    fn toml(&self) -> Option<String> {
        self.as_slice().toml()
    }
}

impl<T: TomlValue> TomlValue for Option<T> {
    fn toml(&self) -> Option<String> {
        self.as_ref().and_then(TomlValue::toml)
    }
}

impl<T: TomlValue + ?Sized> TomlValue for &T {
    fn toml(&self) -> Option<String> {
        (**self).toml()
    }
}

/// A scenario file being written, table after table.
#[derive(Debug, Default)]
pub(crate) struct TableWriter {
    out: String,
}

impl TableWriter {
    /// Starts the table `[name]` (a blank line before it unless first).
    pub fn table(&mut self, name: &str) {
        self.open(&format!("[{name}]"));
    }

    /// Starts one table of the array `[[name]]`.
    pub fn array_table(&mut self, name: &str) {
        self.open(&format!("[[{name}]]"));
    }

    fn open(&mut self, head: &str) {
        if !self.out.is_empty() {
            self.out.push('\n');
        }
        self.out.push_str(head);
        self.out.push('\n');
    }

    /// `key = value`, or nothing when the value is `None`.
    pub fn put<V: TomlValue + ?Sized>(&mut self, key: &str, value: &V) {
        if let Some(v) = value.toml() {
            let _ = writeln!(self.out, "{key} = {v}");
        }
    }

    /// `key = "spelling"` of a [`Choice`], or nothing for `None`.
    pub fn choice<C: Choice + PartialEq>(&mut self, key: &str, value: Option<C>) {
        if let Some(c) = value {
            self.put(key, c.name());
        }
    }

    /// `key = [low, high]` of a pair, or nothing for `None`.
    pub fn pair(&mut self, key: &str, value: Option<(f64, f64)>) {
        if let Some((lo, hi)) = value {
            self.put(key, &[lo, hi][..]);
        }
    }

    /// `key = { k = v, … }`: an inline table of the pairs whose value is not `None`.
    pub fn inline(&mut self, key: &str, pairs: &[(&str, &dyn TomlValue)]) {
        let items: Vec<String> = pairs
            .iter()
            .filter_map(|(k, v)| v.toml().map(|v| format!("{k} = {v}")))
            .collect();
        let _ = writeln!(self.out, "{key} = {{ {} }}", items.join(", "));
    }

    /// The text written.
    pub fn finish(self) -> String {
        self.out
    }
}
