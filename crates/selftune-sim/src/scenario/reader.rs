//! A checked reader over toml's spanned document tree.
//!
//! serde's `flatten` and untagged enums lose toml's positions, so scenario
//! files are read in a second pass over [`toml::de::DeTable`]: every access
//! names its key, every error carries the key's dotted path and its line, and
//! [`TableReader::finish`] refuses the keys nobody asked for, listing the ones
//! that were asked for (so each key is written once, where it is read).
//! Values with a fixed set of spellings are [`Choice`] enums.

use std::collections::BTreeMap;
use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// An error in a scenario file, naming the key and its line.
///
/// It reads `line 3: `simulation.sample_time`: …`; an error of the whole file
/// (a missing section, an empty file) reads `the file: `plant`: …`, and a
/// syntax error, which has no key, reads `line 3: …`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", describe(*.line, .key, .message))]
pub struct ScenarioError {
    /// The 1-based line of the offending key or value (0 when not from a file).
    pub line: usize,
    /// The dotted path of the key (`controller.control_penalty`, `event[2].time`).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl ScenarioError {
    /// An error not tied to a line of the file.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            line: 0,
            key: key.into(),
            message: message.into(),
        }
    }
}

fn describe(line: usize, key: &str, message: &str) -> String {
    let place = if line == 0 {
        "the file".to_string()
    } else {
        format!("line {line}")
    };
    if key.is_empty() {
        format!("{place}: {message}")
    } else {
        format!("{place}: `{key}`: {message}")
    }
}

/// Line starts of the source, for offsets → lines.
#[derive(Debug, Clone)]
pub(crate) struct Lines {
    starts: Vec<usize>,
}

impl Lines {
    pub fn new(src: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(src.match_indices('\n').map(|(i, _)| i + 1));
        Self { starts }
    }
    pub fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset)
    }
}

/// Records the line of every key read, for errors found after parsing.
pub(crate) type LineMap = BTreeMap<String, usize>;

/// A value spelled as one of a fixed set of strings in a scenario file.
pub trait Choice: Copy + Sized + 'static {
    /// Every spelling and its value, in the order error messages list them.
    const CHOICES: &'static [(&'static str, Self)];

    /// The spelling of `self` in a scenario file.
    fn name(self) -> &'static str
    where
        Self: PartialEq,
    {
        Self::CHOICES
            .iter()
            .find(|(_, v)| *v == self)
            .map_or("", |(n, _)| n)
    }

    /// The spellings, comma-separated (for messages).
    fn names() -> String {
        Self::CHOICES
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Declares a [`Choice`] enum: its variants, their spellings and docs.
macro_rules! choice {
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $spelling:literal, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum $name {
            $( $(#[$vmeta])* $variant, )+
        }
        impl $crate::scenario::Choice for $name {
            const CHOICES: &'static [(&'static str, Self)] = &[$(($spelling, Self::$variant)),+];
        }
        impl core::fmt::Display for $name {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str($crate::scenario::Choice::name(*self))
            }
        }
    };
}
pub(crate) use choice;

/// A table being read.
pub(crate) struct TableReader<'a, 'i> {
    lines: &'a Lines,
    path: String,
    line: usize,
    table: &'a DeTable<'i>,
    asked: Vec<&'static str>,
    seen: &'a mut LineMap,
}

fn type_name(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a datetime",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

fn number(v: &DeValue<'_>) -> Option<f64> {
    match v {
        DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
        DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix())
            .ok()
            .map(|v| v as f64),
        _ => None,
    }
}

impl<'a, 'i> TableReader<'a, 'i> {
    pub fn new(
        lines: &'a Lines,
        path: impl Into<String>,
        table: &'a DeTable<'i>,
        span: Range<usize>,
        seen: &'a mut LineMap,
    ) -> Self {
        Self {
            lines,
            path: path.into(),
            line: lines.line(span.start),
            table,
            asked: Vec::new(),
            seen,
        }
    }

    /// The dotted path of `key`.
    pub fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    /// The table's own line.
    pub fn line(&self) -> usize {
        self.line
    }

    /// An error at this table.
    pub fn error_here(&self, key: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            line: self.line,
            key: self.key_path(key),
            message: message.into(),
        }
    }

    fn get(&mut self, key: &'static str) -> Option<(&'a Spanned<DeValue<'i>>, usize)> {
        if !self.asked.contains(&key) {
            self.asked.push(key);
        }
        let (k, v) = self
            .table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)?;
        let line = self.lines.line(k.span().start);
        self.seen.insert(self.key_path(key), line);
        Some((v, line))
    }

    fn err(&self, key: &str, line: usize, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            line,
            key: self.key_path(key),
            message: message.into(),
        }
    }

    /// The line of `key` if the table has it (without reading it).
    pub fn line_if_present(&self, key: &str) -> Option<usize> {
        self.table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)
            .map(|(k, _)| self.lines.line(k.span().start))
    }

    /// An error at `key`'s own line (the table's line if absent).
    pub fn error_at_key(&self, key: &str, message: impl Into<String>) -> ScenarioError {
        self.err(key, self.line_of_key(key), message)
    }

    /// A finite number (an integer is accepted), if present.
    pub fn f64(&mut self, key: &'static str) -> Result<Option<f64>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        match number(v.get_ref()) {
            Some(x) if x.is_finite() => Ok(Some(x)),
            Some(_) => Err(self.err(key, line, "must be a finite number")),
            None => Err(self.err(
                key,
                line,
                format!("expected a number, found {}", type_name(v.get_ref())),
            )),
        }
    }

    /// A finite number checked by `ok`, whose failure message is `rule`.
    pub fn f64_where(
        &mut self,
        key: &'static str,
        ok: impl Fn(f64) -> bool,
        rule: &str,
    ) -> Result<Option<f64>, ScenarioError> {
        let line = self.line_of_key(key);
        match self.f64(key)? {
            Some(v) if !ok(v) => Err(self.err(key, line, format!("{v} is out of range: {rule}"))),
            other => Ok(other),
        }
    }

    /// A positive finite number.
    pub fn positive(&mut self, key: &'static str) -> Result<Option<f64>, ScenarioError> {
        self.f64_where(key, |v| v > 0.0, "must be positive")
    }

    /// A non-negative finite number.
    pub fn non_negative(&mut self, key: &'static str) -> Result<Option<f64>, ScenarioError> {
        self.f64_where(key, |v| v >= 0.0, "must be non-negative")
    }

    fn line_of_key(&self, key: &str) -> usize {
        self.table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)
            .map_or(self.line, |(k, _)| self.lines.line(k.span().start))
    }

    /// A non-negative integer within TOML's range (at most `i64::MAX`), if present.
    pub fn u64(&mut self, key: &'static str) -> Result<Option<u64>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            // TOML integers are 64-bit signed: a larger literal is not TOML.
            DeValue::Integer(i) => {
                match i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()) {
                    Ok(v) if v >= 0 => Ok(Some(v as u64)),
                    Ok(_) => Err(self.err(key, line, "must be a non-negative integer")),
                    Err(_) => Err(self.err(
                        key,
                        line,
                        format!("is outside TOML's integer range (at most {})", i64::MAX),
                    )),
                }
            }
            other => Err(self.err(
                key,
                line,
                format!("expected an integer, found {}", type_name(other)),
            )),
        }
    }

    /// An integer in `lo..=hi`, if present.
    pub fn usize_in(
        &mut self,
        key: &'static str,
        lo: usize,
        hi: usize,
    ) -> Result<Option<usize>, ScenarioError> {
        let line = self.line_of_key(key);
        match self.u64(key)? {
            Some(v) if (v as u128) < lo as u128 || v as u128 > hi as u128 => Err(self.err(
                key,
                line,
                format!("{v} is out of range: must be between {lo} and {hi}"),
            )),
            Some(v) => Ok(Some(v as usize)),
            None => Ok(None),
        }
    }

    /// An integer in `lo..=hi` or an array of them, if present (a single
    /// integer is a list of one).
    pub fn usize_list_in(
        &mut self,
        key: &'static str,
        lo: usize,
        hi: usize,
    ) -> Result<Option<Vec<usize>>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        let one = |item: &DeValue<'_>, line: usize, what: &str| -> Result<usize, ScenarioError> {
            let n = match item {
                DeValue::Integer(i) => {
                    i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()).ok()
                }
                _ => None,
            };
            match n {
                Some(n) if n >= lo as i64 && n <= hi as i64 => Ok(n as usize),
                Some(n) => Err(self.err(
                    key,
                    line,
                    format!("{what}{n} is out of range: must be between {lo} and {hi}"),
                )),
                None => Err(self.err(
                    key,
                    line,
                    format!("{what}expected an integer, found {}", type_name(item)),
                )),
            }
        };
        match v.get_ref() {
            DeValue::Array(items) => items
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    one(
                        item.get_ref(),
                        self.lines.line(item.span().start),
                        &format!("element {i}: "),
                    )
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            other => one(other, line, "").map(|n| Some(vec![n])),
        }
    }

    /// An array of strings, if present.
    pub fn string_array(
        &mut self,
        key: &'static str,
    ) -> Result<Option<Vec<String>>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.err(
                key,
                line,
                format!(
                    "expected an array of strings, found {}",
                    type_name(v.get_ref())
                ),
            ));
        };
        items
            .iter()
            .enumerate()
            .map(|(i, item)| match item.get_ref() {
                DeValue::String(s) => Ok(s.to_string()),
                other => Err(self.err(
                    key,
                    self.lines.line(item.span().start),
                    format!("element {i}: expected a string, found {}", type_name(other)),
                )),
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    /// A boolean, if present.
    pub fn bool(&mut self, key: &'static str) -> Result<Option<bool>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::Boolean(b) => Ok(Some(*b)),
            other => Err(self.err(
                key,
                line,
                format!("expected a boolean, found {}", type_name(other)),
            )),
        }
    }

    /// A string, if present.
    pub fn string(&mut self, key: &'static str) -> Result<Option<String>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::String(s) => Ok(Some(s.to_string())),
            other => Err(self.err(
                key,
                line,
                format!("expected a string, found {}", type_name(other)),
            )),
        }
    }

    /// One of `T`'s spellings, if present.
    pub fn choice<T: Choice>(&mut self, key: &'static str) -> Result<Option<T>, ScenarioError> {
        let line = self.line_of_key(key);
        match self.string(key)? {
            Some(s) => T::CHOICES
                .iter()
                .find(|(n, _)| *n == s)
                .map(|(_, v)| Some(*v))
                .ok_or_else(|| {
                    self.err(
                        key,
                        line,
                        format!("unknown value \"{s}\" (expected one of: {})", T::names()),
                    )
                }),
            None => Ok(None),
        }
    }

    /// An array of finite numbers, if present.
    pub fn f64_array(&mut self, key: &'static str) -> Result<Option<Vec<f64>>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.err(
                key,
                line,
                format!(
                    "expected an array of numbers, found {}",
                    type_name(v.get_ref())
                ),
            ));
        };
        items
            .iter()
            .enumerate()
            .map(|(i, item)| {
                number(item.get_ref())
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        self.err(
                            key,
                            self.lines.line(item.span().start),
                            format!("element {i} must be a finite number"),
                        )
                    })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    /// An array of arrays of finite numbers (a matrix by rows; the rows'
    /// lengths are not checked here), if present.
    pub fn f64_matrix(
        &mut self,
        key: &'static str,
    ) -> Result<Option<Vec<Vec<f64>>>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        let expected = |found: &DeValue<'_>| {
            format!(
                "expected an array of rows (arrays of numbers), found {}",
                type_name(found)
            )
        };
        let DeValue::Array(rows) = v.get_ref() else {
            return Err(self.err(key, line, expected(v.get_ref())));
        };
        let mut out = Vec::with_capacity(rows.len());
        for (i, row) in rows.iter().enumerate() {
            let row_line = self.lines.line(row.span().start);
            let DeValue::Array(items) = row.get_ref() else {
                return Err(self.err(
                    key,
                    row_line,
                    format!("row {i}: {}", expected(row.get_ref())),
                ));
            };
            let mut r = Vec::with_capacity(items.len());
            for (j, item) in items.iter().enumerate() {
                match number(item.get_ref()).filter(|x| x.is_finite()) {
                    Some(x) => r.push(x),
                    None => {
                        return Err(self.err(
                            key,
                            self.lines.line(item.span().start),
                            format!("element [{i}][{j}] must be a finite number"),
                        ))
                    }
                }
            }
            out.push(r);
        }
        Ok(Some(out))
    }

    /// A sub-table, if present.
    pub fn table(
        &mut self,
        key: &'static str,
    ) -> Result<Option<TableReader<'_, 'i>>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::Table(t) => Ok(Some(TableReader::new(
                self.lines,
                self.key_path(key),
                t,
                v.span(),
                self.seen,
            ))),
            other => Err(self.err(
                key,
                line,
                format!("expected a table, found {}", type_name(other)),
            )),
        }
    }

    /// The tables of an array of tables (`[[event]]`), with their spans.
    pub fn array_of_tables(
        &mut self,
        key: &'static str,
    ) -> Result<Vec<(&'a DeTable<'i>, Range<usize>)>, ScenarioError> {
        let Some((v, line)) = self.get(key) else {
            return Ok(Vec::new());
        };
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.err(
                key,
                line,
                format!(
                    "expected an array of tables ([[{key}]]), found {}",
                    type_name(v.get_ref())
                ),
            ));
        };
        items
            .iter()
            .map(|item| match item.get_ref() {
                DeValue::Table(t) => Ok((t, item.span())),
                other => Err(self.err(
                    key,
                    self.lines.line(item.span().start),
                    format!("expected a table, found {}", type_name(other)),
                )),
            })
            .collect()
    }

    /// The reader's line map (to open sibling readers on array elements).
    pub fn parts(&mut self) -> (&'a Lines, &mut LineMap) {
        (self.lines, self.seen)
    }

    /// The keys asked for so far, in order.
    #[cfg(test)]
    pub fn asked(&self) -> &[&'static str] {
        &self.asked
    }

    /// Refuses every key that was not asked for, listing those that were.
    pub fn finish(self) -> Result<(), ScenarioError> {
        for (k, _) in self.table.iter() {
            let name = k.get_ref().as_ref();
            if !self.asked.contains(&name) {
                let mut msg = "unknown key".to_string();
                if !self.asked.is_empty() {
                    msg.push_str(&format!(" (expected one of: {})", self.asked.join(", ")));
                }
                return Err(self.err(name, self.lines.line(k.span().start), msg));
            }
        }
        Ok(())
    }
}
