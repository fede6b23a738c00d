//! Overriding one value of a scenario by its dotted path, before it is parsed: the basis of
//! `nanoservo sweep --param PATH` and of the paper reproductions' variants.
//!
//! A path is a sequence of keys and array indices, e.g. `duration_s`,
//! `actuator[1].plant.modes[0].f0_hz` or `actuator[0].afc.lambda`. The value replaces an
//! existing one (a typo in the path is an error, never a silently added key); only a table's
//! *missing* last key is created, so an optional setting can be switched on.

use super::ScenarioError;
use toml::{Table, Value};

/// One step of a path.
#[derive(Clone, Debug, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

fn steps(path: &str) -> Result<Vec<Step>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return Err(format!("`{path}`: empty key"));
        }
        out.push(Step::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .filter(|_| rest.starts_with('['))
                .ok_or_else(|| format!("`{path}`: expected `[index]`"))?;
            let idx = rest[1..close]
                .parse::<usize>()
                .map_err(|_| format!("`{path}`: `{}` is not an index", &rest[1..close]))?;
            out.push(Step::Index(idx));
            rest = &rest[close + 1..];
        }
    }
    Ok(out)
}

/// Sets `path` to `value` in `table`.
pub fn set_value(table: &mut Table, path: &str, value: Value) -> Result<(), String> {
    let steps = steps(path)?;
    let (last, init) = steps
        .split_last()
        .ok_or_else(|| format!("`{path}`: empty path"))?;
    let mut cur: &mut Value = table
        .get_mut(match &init.first() {
            Some(Step::Key(k)) => k.as_str(),
            _ => match last {
                Step::Key(k) => {
                    table.insert(k.clone(), value);
                    return Ok(());
                }
                Step::Index(_) => return Err(format!("`{path}`: starts with an index")),
            },
        })
        .ok_or_else(|| format!("`{path}`: no such key"))?;
    for s in init.iter().skip(1) {
        cur = match s {
            Step::Key(k) => cur
                .as_table_mut()
                .ok_or_else(|| format!("`{path}`: `{k}` is below a value that is not a table"))?
                .get_mut(k)
                .ok_or_else(|| format!("`{path}`: no key `{k}`"))?,
            Step::Index(i) => {
                let a = cur
                    .as_array_mut()
                    .ok_or_else(|| format!("`{path}`: [{i}] of a value that is not an array"))?;
                let n = a.len();
                a.get_mut(*i)
                    .ok_or_else(|| format!("`{path}`: index {i} out of 0..{n}"))?
            }
        };
    }
    match last {
        Step::Key(k) => {
            let t = cur
                .as_table_mut()
                .ok_or_else(|| format!("`{path}`: `{k}` is below a value that is not a table"))?;
            t.insert(k.clone(), value);
        }
        Step::Index(i) => {
            let a = cur
                .as_array_mut()
                .ok_or_else(|| format!("`{path}`: [{i}] of a value that is not an array"))?;
            let n = a.len();
            *a.get_mut(*i)
                .ok_or_else(|| format!("`{path}`: index {i} out of 0..{n}"))? = value;
        }
    }
    Ok(())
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
/// messages. The text is rewritten (comments dropped); [`Rewritten::relocate`] turns an
/// error's position in it back into one in `src`.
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

/// `src` with every `(path, value)` applied, as TOML text (comments are dropped; error
/// positions then refer to the rewritten text: [`rewrite`] keeps what it takes to move them
/// back).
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
    let mut t: Table = src.parse().map_err(|e: toml::de::Error| ScenarioError {
        file: file.to_string(),
        at: e.span().map(|r| super::line_col(src, r.start)),
        message: e.message().to_string(),
    })?;
    for (p, v) in overrides {
        set_value(&mut t, p, v.clone()).map_err(|m| ScenarioError {
            file: file.to_string(),
            at: None,
            message: format!("{}: {m}", label(flag, p, v)),
        })?;
    }
    toml::to_string(&t).map_err(|e| ScenarioError {
        file: file.to_string(),
        at: None,
        message: format!("override: {e}"),
    })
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

    #[test]
    fn values_parse_as_toml_or_words() {
        assert_eq!(parse_value("[1.0, 2.0]").as_array().map(Vec::len), Some(2));
        assert_eq!(parse_value("auto").as_str(), Some("auto"));
        assert_eq!(parse_value("\"auto\"").as_str(), Some("auto"));
        assert_eq!(parse_value("true").as_bool(), Some(true));
    }
}
