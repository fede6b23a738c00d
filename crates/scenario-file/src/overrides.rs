//! Overriding one value of a scenario by its dotted path, before it is parsed: the basis of
//! `nanoservo sweep --param PATH` and of the paper reproductions' variants.
//!
//! A path is a sequence of keys and array indices, e.g. `duration_s`,
//! `actuator[1].plant.modes[0].f0_hz` or `actuator[0].afc.lambda`. The value replaces an
//! existing one (a typo in the path is an error, never a silently added key); only a table's
//! *missing* last key is created, so an optional setting can be switched on.

use super::ScenarioError;
use toml::{Table, Value};
use toml_edit::{DocumentMut, Item, TableLike};

/// One step of a path.
#[derive(Clone, Debug, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// Why an override's path or value cannot be applied to a document ([`set_value`]); each
/// message starts with the path in backticks.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OverrideError {
    /// A dotted part with no key (`a..b`, `.a`, `[0]`).
    #[error("`{path}`: empty key")]
    EmptyKey {
        /// The path as given.
        path: String,
    },
    /// A `[` without its `]`, or text after `]` that is not another `[index]`.
    #[error("`{path}`: expected `[index]`")]
    ExpectedIndex {
        /// The path as given.
        path: String,
    },
    /// `[text]` where `text` is not a non-negative integer.
    #[error("`{path}`: `{text}` is not an index")]
    NotAnIndex {
        /// The path as given.
        path: String,
        /// What stands between the brackets.
        text: String,
    },
    /// A path with no step.
    #[error("`{path}`: empty path")]
    EmptyPath {
        /// The path as given.
        path: String,
    },
    /// A path whose first step is an index (the document is a table).
    #[error("`{path}`: starts with an index")]
    StartsWithIndex {
        /// The path as given.
        path: String,
    },
    /// The path's first key is not in the document (a typo is never a new key).
    #[error("`{path}`: no such key")]
    NoSuchKey {
        /// The path as given.
        path: String,
    },
    /// A key below the first is not in its table.
    #[error("`{path}`: no key `{key}`")]
    NoKey {
        /// The path as given.
        path: String,
        /// The missing key.
        key: String,
    },
    /// A key below a value that is not a table.
    #[error("`{path}`: `{key}` is below a value that is not a table")]
    BelowNonTable {
        /// The path as given.
        path: String,
        /// The key.
        key: String,
    },
    /// An index past the end of its array.
    #[error("`{path}`: index {index} out of 0..{len}")]
    IndexOutOfRange {
        /// The path as given.
        path: String,
        /// The index.
        index: usize,
        /// The array's length.
        len: usize,
    },
    /// An index of a value that is not an array.
    #[error("`{path}`: [{index}] of a value that is not an array")]
    IndexOfNonArray {
        /// The path as given.
        path: String,
        /// The index.
        index: usize,
    },
    /// The value cannot be written as TOML (toml_edit's message).
    #[error("`{path}`: value `{text}`: {message}")]
    BadValue {
        /// The path as given.
        path: String,
        /// The value as TOML text.
        text: String,
        /// Why toml_edit refuses it.
        message: String,
    },
}

fn steps(path: &str) -> Result<Vec<Step>, OverrideError> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return Err(OverrideError::EmptyKey { path: path.into() });
        }
        out.push(Step::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .filter(|_| rest.starts_with('['))
                .ok_or_else(|| OverrideError::ExpectedIndex { path: path.into() })?;
            let idx = rest[1..close]
                .parse::<usize>()
                .map_err(|_| OverrideError::NotAnIndex {
                    path: path.into(),
                    text: rest[1..close].into(),
                })?;
            out.push(Step::Index(idx));
            rest = &rest[close + 1..];
        }
    }
    Ok(out)
}

/// Where a path has got to in the document: a table (a `[table]`, an inline table or an
/// element of an array of tables), an array, an array of tables, or a plain value.
enum Cursor<'a> {
    Table(&'a mut dyn TableLike),
    Array(&'a mut toml_edit::Array),
    Tables(&'a mut toml_edit::ArrayOfTables),
    Leaf,
}

impl<'a> Cursor<'a> {
    fn of_item(item: &'a mut Item) -> Self {
        match item {
            Item::Table(t) => Cursor::Table(t),
            Item::ArrayOfTables(a) => Cursor::Tables(a),
            Item::Value(v) => Cursor::of_value(v),
            Item::None => Cursor::Leaf,
        }
    }

    fn of_value(v: &'a mut toml_edit::Value) -> Self {
        match v {
            toml_edit::Value::InlineTable(t) => Cursor::Table(t),
            toml_edit::Value::Array(a) => Cursor::Array(a),
            _ => Cursor::Leaf,
        }
    }
}

/// Sets `path` to `value` in `doc`, in place: the value's surrounding spaces and comments, and
/// every other line of the document, are kept.
pub fn set_value(doc: &mut DocumentMut, path: &str, value: Value) -> Result<(), OverrideError> {
    let steps = steps(path)?;
    let (last, init) = steps
        .split_last()
        .ok_or_else(|| OverrideError::EmptyPath { path: path.into() })?;
    if let (Some(Step::Index(_)), _) | (None, Step::Index(_)) = (init.first(), last) {
        return Err(OverrideError::StartsWithIndex { path: path.into() });
    }
    let value = edit_value(&value, path)?;
    let mut cur = Cursor::Table(doc.as_table_mut());
    for (n, s) in init.iter().enumerate() {
        cur = match (s, cur) {
            (Step::Key(k), Cursor::Table(t)) => Cursor::of_item(t.get_mut(k).ok_or_else(|| {
                if n == 0 {
                    OverrideError::NoSuchKey { path: path.into() }
                } else {
                    OverrideError::NoKey {
                        path: path.into(),
                        key: k.clone(),
                    }
                }
            })?),
            (Step::Key(k), _) => {
                return Err(OverrideError::BelowNonTable {
                    path: path.into(),
                    key: k.clone(),
                })
            }
            (Step::Index(i), Cursor::Array(a)) => {
                let len = a.len();
                Cursor::of_value(a.get_mut(*i).ok_or(OverrideError::IndexOutOfRange {
                    path: path.into(),
                    index: *i,
                    len,
                })?)
            }
            (Step::Index(i), Cursor::Tables(a)) => {
                let len = a.len();
                Cursor::Table(a.get_mut(*i).ok_or(OverrideError::IndexOutOfRange {
                    path: path.into(),
                    index: *i,
                    len,
                })?)
            }
            (Step::Index(i), _) => {
                return Err(OverrideError::IndexOfNonArray {
                    path: path.into(),
                    index: *i,
                })
            }
        };
    }
    match (last, cur) {
        (Step::Key(k), Cursor::Table(t)) => match t.get_mut(k) {
            Some(Item::Value(old)) => {
                let decor = old.decor().clone();
                *old = value;
                *old.decor_mut() = decor;
            }
            Some(item) => *item = Item::Value(value),
            None => {
                t.insert(k, Item::Value(value));
            }
        },
        (Step::Key(k), _) => {
            return Err(OverrideError::BelowNonTable {
                path: path.into(),
                key: k.clone(),
            })
        }
        (Step::Index(i), Cursor::Array(a)) => {
            let len = a.len();
            if *i >= len {
                return Err(OverrideError::IndexOutOfRange {
                    path: path.into(),
                    index: *i,
                    len,
                });
            }
            a.replace(*i, value);
        }
        (Step::Index(i), _) => {
            return Err(OverrideError::IndexOfNonArray {
                path: path.into(),
                index: *i,
            })
        }
    }
    Ok(())
}

/// `v` as an editable TOML value (a table becomes an inline table); `path` is for the error.
fn edit_value(v: &Value, path: &str) -> Result<toml_edit::Value, OverrideError> {
    let text = match v {
        Value::Table(t) => {
            let fields: Vec<String> = t
                .iter()
                .map(|(k, x)| edit_value(x, path).map(|x| format!("{k} = {x}")))
                .collect::<Result<_, _>>()?;
            format!("{{ {} }}", fields.join(", "))
        }
        Value::Array(a) => {
            let items: Vec<String> = a
                .iter()
                .map(|x| edit_value(x, path).map(|x| x.to_string()))
                .collect::<Result<_, _>>()?;
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    };
    let mut parsed: toml_edit::Value =
        text.trim()
            .parse()
            .map_err(|e: toml_edit::TomlError| OverrideError::BadValue {
                path: path.into(),
                text: text.clone(),
                message: e.message().to_string(),
            })?;
    parsed.decor_mut().clear();
    Ok(parsed)
}

/// Reads a command-line value: a TOML value (`3.5`, `true`, `"auto"`, `[1, 2]`), or a bare
/// word taken as a string.
pub fn parse_value(text: &str) -> Value {
    let doc = format!("v = {text}");
    match doc.parse::<Table>() {
        Ok(mut t) => t.remove("v").unwrap_or(Value::String(text.to_string())),
        Err(_) => Value::String(text.to_string()),
    }
}

/// How an override was given on the command line, for messages: `--set 'PATH=VALUE'` or
/// `--param 'PATH=VALUE'` (the value as TOML).
pub fn label(flag: &str, path: &str, value: &Value) -> String {
    format!("{flag} '{path}={}'", value.to_string().trim())
}

/// A scenario text with overrides applied, and what it takes to point an error found in it
/// back at the user's own file.
#[derive(Clone, Debug)]
pub struct Rewritten {
    /// The text to parse (the file's text itself when there are no overrides).
    pub text: String,
    original: String,
    /// `(path, label)` of each override, [`label`].
    overrides: Vec<(String, String)>,
}

impl Rewritten {
    /// `e`, found in [`Rewritten::text`], moved to the user's file: an error at a value
    /// that an override set (or below one) is reported as `--set 'PATH=VALUE': …` without a
    /// line; any other is reported at the line and column of the same key or value in the
    /// original file. Errors without a position, or with no overrides, are unchanged.
    pub fn relocate(&self, e: ScenarioError) -> ScenarioError {
        let Some(at) = e.at.filter(|_| !self.overrides.is_empty()) else {
            return e;
        };
        let pos = super::spans::offset_of(&self.text, at);
        let here = super::spans::SpanIndex::new(&self.text);
        let Some((path, part, start)) = here.at(pos) else {
            return ScenarioError { at: None, ..e };
        };
        let below = |o: &str| {
            path == o
                || path
                    .strip_prefix(o)
                    .is_some_and(|r| r.starts_with('.') || r.starts_with('['))
        };
        if let Some((_, label)) = self.overrides.iter().find(|(o, _)| below(o)) {
            return ScenarioError {
                at: None,
                message: format!("{label}: {}", e.message),
                ..e
            };
        }
        let there = super::spans::SpanIndex::new(&self.original);
        match there.span(path, part) {
            Some(r) => {
                let p = (r.start + (pos - start)).min(r.end.max(r.start));
                ScenarioError {
                    at: Some(super::line_col(&self.original, p)),
                    ..e
                }
            }
            None => ScenarioError { at: None, ..e },
        }
    }
}

/// `src` with every `(path, value)` applied, labelled `flag` (`--set` or `--param`) in
/// messages. Each value is replaced in place in `src`'s own text (lines, spaces and comments
/// kept; a created key adds a line at the end of its table), so positions mostly stay where
/// they were; [`Rewritten::relocate`] turns an error's position in it back into one in `src`
/// exactly, and names the override for an error at an overridden value.
pub fn rewrite(
    src: &str,
    file: &str,
    overrides: &[(String, Value)],
    flag: &str,
) -> Result<Rewritten, ScenarioError> {
    let labels = overrides
        .iter()
        .map(|(p, v)| (p.clone(), label(flag, p, v)))
        .collect();
    Ok(Rewritten {
        text: apply_labelled(src, file, overrides, flag)?,
        original: src.to_string(),
        overrides: labels,
    })
}

/// `src` with every `(path, value)` applied, as TOML text (edited in place, see [`rewrite`],
/// which also keeps what it takes to move an error's position back to `src`).
pub fn apply(
    src: &str,
    file: &str,
    overrides: &[(String, Value)],
) -> Result<String, ScenarioError> {
    apply_labelled(src, file, overrides, "--set")
}

fn apply_labelled(
    src: &str,
    file: &str,
    overrides: &[(String, Value)],
    flag: &str,
) -> Result<String, ScenarioError> {
    if overrides.is_empty() {
        return Ok(src.to_string());
    }
    let mut doc: DocumentMut = src
        .parse()
        .map_err(|e: toml_edit::TomlError| ScenarioError {
            file: file.to_string(),
            at: e.span().map(|r| super::line_col(src, r.start)),
            message: e.message().to_string(),
        })?;
    for (p, v) in overrides {
        set_value(&mut doc, p, v.clone()).map_err(|m| ScenarioError {
            file: file.to_string(),
            at: None,
            message: format!("{}: {m}", label(flag, p, v)),
        })?;
    }
    Ok(doc.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = "a = 1.0\n[[act]]\nname = \"x\"\nm = [{ f = 2.0 }, { f = 3.0 }]\n";

    #[test]
    fn nested_paths_replace_values() {
        let out = apply(SRC, "f", &[("act[0].m[1].f".into(), parse_value("7.5"))]).unwrap();
        let t: Table = out.parse().unwrap();
        assert_eq!(t["act"][0]["m"][1]["f"].as_float(), Some(7.5));
        assert_eq!(t["act"][0]["m"][0]["f"].as_float(), Some(2.0));
        let out = apply(SRC, "f", &[("a".into(), parse_value("4"))]).unwrap();
        assert_eq!(out.parse::<Table>().unwrap()["a"].as_integer(), Some(4));
    }

    #[test]
    fn typos_and_bad_indices_are_errors() {
        for bad in [
            "act[2].name",
            "acts[0].name",
            "act[0].q.f",
            "act[x]",
            "a.b",
            "",
        ] {
            let r = apply(SRC, "f.toml", &[(bad.into(), parse_value("1"))]);
            assert!(r.is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn a_missing_last_key_is_created() {
        let out = apply(SRC, "f", &[("act[0].stroke".into(), parse_value("2.0"))]).unwrap();
        assert_eq!(
            out.parse::<Table>().unwrap()["act"][0]["stroke"].as_float(),
            Some(2.0)
        );
    }

    /// An override edits the value in place: every other line, comment and space of the file
    /// is kept (so an error found later is still at the user's line), and so is the
    /// overridden value's own surrounding text.
    #[test]
    fn overrides_keep_every_other_line_and_comment() {
        let src = "# a comment\na = 1.0   # units\n[[act]]\nname = \"x\"\nm = [{ f = 2.0 }, { f = 3.0 }]  # modes\n[[act]]\nname = \"y\"\n";
        let sets = [
            ("a".to_string(), parse_value("-4.5")),
            ("act[0].m[1].f".to_string(), parse_value("7")),
            ("act[1].name".to_string(), parse_value("z")),
            (
                "act[0].m[0]".to_string(),
                parse_value("{ f = 9.0, g = [1, 2] }"),
            ),
        ];
        let out = apply(src, "f", &sets).unwrap();
        let expected = "# a comment\na = -4.5   # units\n[[act]]\nname = \"x\"\nm = [{ f = 9.0, g = [1, 2] }, { f = 7 }]  # modes\n[[act]]\nname = \"z\"\n";
        assert_eq!(out, expected);
        // arrays of tables and inline arrays are both indexable; a key below a number is not
        let e = apply(src, "f", &[("a.b".into(), parse_value("1"))]).unwrap_err();
        assert!(
            e.message.contains("below a value that is not a table"),
            "{e}"
        );
        let e = apply(src, "f", &[("act[2].name".into(), parse_value("1"))]).unwrap_err();
        assert!(e.message.contains("index 2 out of 0..2"), "{e}");
    }

    #[test]
    fn values_parse_as_toml_or_words() {
        assert_eq!(parse_value("[1.0, 2.0]").as_array().map(Vec::len), Some(2));
        assert_eq!(parse_value("auto").as_str(), Some("auto"));
        assert_eq!(parse_value("\"auto\"").as_str(), Some("auto"));
        assert_eq!(parse_value("true").as_bool(), Some(true));
    }
}
