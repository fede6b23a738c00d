//! Plain-text tables for the human-readable output of the `nanoservo` command line.
//!
//! Everything fits [`TEXT_WIDTH`] columns: a table wider than that moves its note column
//! below the table as numbered notes, wraps its first column, and at last splits its other
//! columns into stacked groups that each repeat the first column ([`Table::render`]); prose
//! is wrapped by [`wrap`].

/// Column alignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    /// Left-aligned (text).
    Left,
    /// Right-aligned (numbers).
    Right,
}

/// A table of strings rendered with aligned columns and a rule under the header.
#[derive(Clone, Debug, Default)]
pub struct Table {
    title: Option<String>,
    headers: Vec<String>,
    align: Vec<Align>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headers; the first column is left-aligned, the rest right.
    pub fn new<S: Into<String>>(headers: impl IntoIterator<Item = S>) -> Self {
        let headers: Vec<String> = headers.into_iter().map(Into::into).collect();
        let align = (0..headers.len())
            .map(|i| if i == 0 { Align::Left } else { Align::Right })
            .collect();
        Self {
            title: None,
            headers,
            align,
            rows: Vec::new(),
        }
    }

    /// Sets a title printed above the table.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// Sets the alignment of column `i` (ignored if out of range).
    pub fn align(mut self, i: usize, a: Align) -> Self {
        if let Some(x) = self.align.get_mut(i) {
            *x = a;
        }
        self
    }

    /// Appends a row (missing cells are blank, extra cells are dropped).
    pub fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        let mut r: Vec<String> = cells.into_iter().map(Into::into).collect();
        r.resize(self.headers.len(), String::new());
        self.rows.push(r);
    }

    /// The table as text, ending with a newline, no line longer than [`TEXT_WIDTH`] (a cell
    /// that is one longer word than that excepted).
    ///
    /// A wider table is made narrower in three steps, each only when still needed: a
    /// left-aligned last column (notes) becomes `[k]` references with the notes wrapped below
    /// the table; the first column is wrapped onto continuation lines (to no less than
    /// [`MIN_FIRST_COLUMN`]); the other columns are split into groups rendered one below the
    /// other, each with the first column again.
    pub fn render(&self) -> String {
        let mut out = String::new();
        if let Some(t) = &self.title {
            out.push_str(&wrap(t, TEXT_WIDTH, ""));
        }
        let (table, notes) = self.with_notes_below();
        for group in table.column_groups() {
            out.push_str(&group.render_fitted());
        }
        for (k, note) in notes.iter().enumerate() {
            out.push_str(&wrap(note, TEXT_WIDTH, &format!("[{}] ", k + 1)));
        }
        out
    }

    /// Column widths: the widest cell (or header) of each column, in characters.
    fn widths(&self) -> Vec<usize> {
        let mut width: Vec<usize> = self.headers.iter().map(|h| h.chars().count()).collect();
        for r in &self.rows {
            for (w, c) in width.iter_mut().zip(r) {
                *w = (*w).max(c.chars().count());
            }
        }
        width
    }

    /// The rendered width of columns of these widths (two spaces between columns).
    fn total(width: &[usize]) -> usize {
        width.iter().sum::<usize>() + 2 * width.len().saturating_sub(1)
    }

    /// When too wide and the last column is left-aligned text: that column's cells become
    /// `[k]` and are returned as the notes to print below the table.
    fn with_notes_below(&self) -> (Table, Vec<String>) {
        let n = self.headers.len();
        let notes_column = n >= 2 && self.align.last() == Some(&Align::Left);
        if !notes_column || Self::total(&self.widths()) <= TEXT_WIDTH {
            return (self.clone(), Vec::new());
        }
        let mut table = self.clone();
        let mut notes = Vec::new();
        for r in &mut table.rows {
            if let Some(cell) = r.last_mut().filter(|c| !c.is_empty()) {
                notes.push(core::mem::take(cell));
                *cell = format!("[{}]", notes.len());
            }
        }
        (table, notes)
    }

    /// The table split into groups of columns that each fit [`TEXT_WIDTH`] beside the first
    /// column (after wrapping it to no less than [`MIN_FIRST_COLUMN`]); one group if it fits.
    fn column_groups(&self) -> Vec<Table> {
        let width = self.widths();
        let (Some(&first), Some(rest)) = (width.first(), width.get(1..)) else {
            return vec![self.clone()];
        };
        if Self::total(&width) <= TEXT_WIDTH || rest.is_empty() {
            return vec![self.clone()];
        }
        let first =
            first.min(MIN_FIRST_COLUMN.max(TEXT_WIDTH.saturating_sub(Self::total(rest) + 2)));
        // The fewest groups of equal size that fit (equal sizes keep column pairs together).
        let fits = |cols: &[usize]| first + cols.iter().map(|w| 2 + w).sum::<usize>() <= TEXT_WIDTH;
        let columns: Vec<usize> = (1..width.len()).collect();
        let size = (1..=rest.len())
            .map(|groups| rest.len().div_ceil(groups))
            .find(|&size| rest.chunks(size).all(fits))
            .unwrap_or(1);
        let groups: Vec<&[usize]> = columns.chunks(size).collect();
        groups
            .iter()
            .map(|cols| self.columns(first, cols))
            .collect()
    }

    /// The first column (wrapped to `first` characters) and the columns `cols`, no title.
    fn columns(&self, first: usize, cols: &[usize]) -> Table {
        let pick = |cells: &[String]| -> Vec<String> {
            cols.iter()
                .map(|&i| cells.get(i).cloned().unwrap_or_default())
                .collect()
        };
        let mut t = Table {
            title: None,
            headers: Vec::new(),
            align: Vec::new(),
            rows: Vec::new(),
        };
        t.headers
            .push(self.headers.first().cloned().unwrap_or_default());
        t.headers.extend(pick(&self.headers));
        t.align
            .push(self.align.first().copied().unwrap_or(Align::Left));
        t.align.extend(
            cols.iter()
                .map(|&i| self.align.get(i).copied().unwrap_or(Align::Right)),
        );
        for r in &self.rows {
            let label = r.first().map_or("", String::as_str);
            let mut lines = wrap(label, first, "")
                .lines()
                .map(str::to_string)
                .collect::<Vec<_>>();
            if lines.is_empty() {
                lines.push(String::new());
            }
            let last = lines.pop().unwrap_or_default();
            for l in lines {
                let mut continuation = vec![l];
                continuation.resize(cols.len() + 1, String::new());
                t.rows.push(continuation);
            }
            let mut row = vec![last];
            row.extend(pick(r));
            t.rows.push(row);
        }
        t
    }

    /// Header, rule and rows with the columns padded to their widths.
    fn render_fitted(&self) -> String {
        let n = self.headers.len();
        let width = self.widths();
        let line = |cells: &[String]| -> String {
            let mut s = String::new();
            for (i, (c, w)) in cells.iter().zip(&width).enumerate() {
                if i > 0 {
                    s.push_str("  ");
                }
                let pad = w.saturating_sub(c.chars().count());
                let right = self.align.get(i) == Some(&Align::Right);
                if right {
                    s.push_str(&" ".repeat(pad));
                }
                s.push_str(c);
                if !right && i + 1 < n {
                    s.push_str(&" ".repeat(pad));
                }
            }
            s.trim_end().to_string()
        };
        let mut out = line(&self.headers);
        out.push('\n');
        out.push_str(&"-".repeat(Self::total(&width)));
        out.push('\n');
        for r in &self.rows {
            out.push_str(&line(r));
            out.push('\n');
        }
        out
    }
}

/// The widest line of the command line's text output, characters.
pub const TEXT_WIDTH: usize = 120;

/// A table's first column is wrapped to no fewer characters than this.
pub const MIN_FIRST_COLUMN: usize = 32;

/// `text` wrapped at spaces into lines of at most `width` characters (a longer word stays
/// whole), the first line starting with `first_prefix`, the others indented by as many
/// spaces; each line ends with a newline. Existing newlines are kept.
///
/// ```
/// use report::table::wrap;
/// assert_eq!(wrap("aa bb cc", 5, ""), "aa bb\ncc\n");
/// assert_eq!(wrap("aa bb cc", 8, "- "), "- aa bb\n  cc\n");
/// ```
pub fn wrap(text: &str, width: usize, first_prefix: &str) -> String {
    let indent = " ".repeat(first_prefix.chars().count());
    let mut out = String::new();
    for paragraph in text.lines() {
        let mut line = if out.is_empty() {
            first_prefix.to_string()
        } else {
            indent.clone()
        };
        let mut empty = true;
        for word in paragraph.split_whitespace() {
            let len = line.chars().count();
            if !empty && len + 1 + word.chars().count() > width {
                out.push_str(&line);
                out.push('\n');
                line = indent.clone();
                empty = true;
            }
            if !empty {
                line.push(' ');
            }
            line.push_str(word);
            empty = false;
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// `x` with `prec` decimals; `inf`/`-inf`/`nan` spelled out.
pub fn num(x: f64, prec: usize) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{x:.prec$}")
    }
}

/// `Some(x)` with `prec` decimals, `None` as `-`.
pub fn opt_num(x: Option<f64>, prec: usize) -> String {
    x.map_or_else(|| "-".to_string(), |v| num(v, prec))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_aligned() {
        let mut t = Table::new(["name", "value"]);
        t.row(["a", "1.0"]);
        t.row(["longer", "10.25"]);
        let s = t.render();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], "name    value");
        assert_eq!(lines[2], "a         1.0");
        assert_eq!(lines[3], "longer  10.25");
        assert_eq!(num(f64::INFINITY, 2), "inf");
        assert_eq!(opt_num(None, 2), "-");
    }

    #[test]
    fn a_wide_table_fits_the_text_width() {
        let mut t = Table::new(["quantity", "paper", "ours", "note"]).align(3, Align::Left);
        t.row([
            "a long quantity name ".repeat(6).trim(),
            "1.00",
            "1.01",
            &"word ".repeat(40),
        ]);
        t.row(["b", "2.00", "2.02", ""]);
        let s = t.render();
        assert!(s.lines().all(|l| l.chars().count() <= TEXT_WIDTH), "{s}");
        assert!(s.contains("[1]") && !s.contains("[2]"), "{s}");
        assert!(s.lines().any(|l| l.starts_with("[1] word word")), "{s}");
        let mut wide = Table::new((0..12).map(|i| format!("column {i} header")));
        wide.row((0..12).map(|i| format!("{i}.000000")));
        let s = wide.render();
        assert!(s.lines().all(|l| l.chars().count() <= TEXT_WIDTH), "{s}");
        assert!(
            s.matches("column 0 header").count() >= 2,
            "groups repeat the first column: {s}"
        );
        assert!(
            (1..12).all(|i| s.contains(&format!("column {i} header"))),
            "{s}"
        );
    }
}
