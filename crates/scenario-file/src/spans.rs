//! Where each key and value of a scenario text is: the dotted path of every entry
//! (`actuator[0].plant.modes[1].zeta`, the paths of [`super::overrides`]) with the byte
//! ranges of its key and its value.
//!
//! Two uses: an error about one value points at that value's line
//! ([`SpanIndex::value`]), and an error found in a text rewritten by `--set` is moved back to
//! the user's own file ([`super::overrides::Rewritten::relocate`]).

use core::ops::Range;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// One entry of a TOML text.
#[derive(Clone, Debug)]
struct Entry {
    path: String,
    key: Option<Range<usize>>,
    value: Range<usize>,
}

/// Which part of an entry a position falls in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The key (`zeta` of `zeta = 0.5`, or a table header's last key).
    Key,
    /// The value.
    Value,
}

/// The entries of a TOML text by path (empty if the text does not parse).
#[derive(Clone, Debug, Default)]
pub struct SpanIndex {
    entries: Vec<Entry>,
}

impl SpanIndex {
    /// Indexes `src`.
    pub fn new(src: &str) -> Self {
        let mut entries = Vec::new();
        if let Ok(root) = DeTable::parse(src) {
            walk_table(root.get_ref(), "", &mut entries);
        }
        Self { entries }
    }

    /// The byte range of the value at `path`.
    pub fn value(&self, path: &str) -> Option<Range<usize>> {
        self.find(path).map(|e| e.value.clone())
    }

    /// The byte range of `part` of the entry at `path` (a value for an array element).
    pub fn span(&self, path: &str, part: Part) -> Option<Range<usize>> {
        let e = self.find(path)?;
        match part {
            Part::Key => e.key.clone().or_else(|| Some(e.value.clone())),
            Part::Value => Some(e.value.clone()),
        }
    }

    /// The innermost entry whose key or value holds byte `pos`: its path, which part, and
    /// where that part starts.
    pub fn at(&self, pos: usize) -> Option<(&str, Part, usize)> {
        let mut best: Option<(&Entry, Part, &Range<usize>)> = None;
        for e in &self.entries {
            for (part, r) in [(Part::Key, e.key.as_ref()), (Part::Value, Some(&e.value))] {
                let Some(r) = r else { continue };
                let holds = r.contains(&pos) || (r.is_empty() && r.start == pos);
                let narrower = best.is_none_or(|(b, _, br)| {
                    r.len() < br.len() || (r.len() == br.len() && e.path.len() > b.path.len())
                });
                if holds && narrower {
                    best = Some((e, part, r));
                }
            }
        }
        best.map(|(e, part, r)| (e.path.as_str(), part, r.start))
    }

    fn find(&self, path: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.path == path)
    }
}

fn walk_table(t: &DeTable<'_>, prefix: &str, out: &mut Vec<Entry>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        out.push(Entry {
            path: path.clone(),
            key: Some(k.span()),
            value: v.span(),
        });
        walk_value(v, &path, out);
    }
}

fn walk_value(v: &Spanned<DeValue<'_>>, path: &str, out: &mut Vec<Entry>) {
    match v.get_ref() {
        DeValue::Table(t) => walk_table(t, path, out),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                out.push(Entry {
                    path: p.clone(),
                    key: None,
                    value: item.span(),
                });
                walk_value(item, &p, out);
            }
        }
        _ => {}
    }
}

/// Byte offset of 1-based `(line, column)` (column in characters) in `src`; the inverse of
/// [`super::line_col`].
pub fn offset_of(src: &str, (line, col): (usize, usize)) -> usize {
    let mut start = 0;
    for _ in 1..line {
        match src.get(start..).and_then(|s| s.find('\n')) {
            Some(i) => start += i + 1,
            None => return src.len(),
        }
    }
    let rest = src.get(start..).unwrap_or("");
    start
        + rest
            .char_indices()
            .nth(col.saturating_sub(1))
            .map_or(rest.len(), |(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str =
        "a = 1.0\n[[act]]\nname = \"x\"\n[act.plant]\nm = [{ f = 2.0 }, { f = 3.0 }]\n";

    #[test]
    fn paths_find_their_values_and_positions_their_paths() {
        let ix = SpanIndex::new(SRC);
        let r = ix.value("act[0].plant.m[1].f").unwrap();
        assert_eq!(&SRC[r.clone()], "3.0");
        let (path, part, start) = ix.at(r.start + 1).unwrap();
        assert_eq!(
            (path, part, start),
            ("act[0].plant.m[1].f", Part::Value, r.start)
        );
        assert_eq!(&SRC[ix.span("act[0].plant", Part::Key).unwrap()], "plant");
        assert!(ix.value("act[1]").is_none());
    }

    #[test]
    fn offsets_invert_line_col() {
        for pos in [0, 5, 9, 20, SRC.len()] {
            assert_eq!(offset_of(SRC, super::super::line_col(SRC, pos)), pos);
        }
    }
}
