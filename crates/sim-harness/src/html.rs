//! `reproduce all --out DIR` also writes `DIR/index.html`: one self-contained page (no
//! network, no scripts) with, per reproduction, its paper-vs-ours tables (the text report)
//! and its figures, the SVG files the reproduction wrote, inlined.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// The page title (also checked by the headless-browser test).
pub const TITLE: &str = "nanoservo: paper reproductions";

/// One reproduction on the page.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// registry name (`afc-diso`, …), the anchor
    pub name: String,
    /// what it reproduces
    pub title: String,
    /// the text report (paper vs ours tables)
    pub text: String,
    /// `(file name, SVG text)` of its figures, by file name
    pub figures: Vec<(String, String)>,
}

/// `(modified, length)` of every `*.svg` in `dir` (empty if it does not exist).
pub fn svg_snapshot(dir: &Path) -> BTreeMap<PathBuf, (Option<SystemTime>, u64)> {
    let mut m = BTreeMap::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "svg") {
                if let Ok(md) = e.metadata() {
                    m.insert(p, (md.modified().ok(), md.len()));
                }
            }
        }
    }
    m
}

/// The SVG files of `dir` that are new or changed since `before` (what one reproduction
/// wrote), read and sorted by name.
pub fn new_figures(
    dir: &Path,
    before: &BTreeMap<PathBuf, (Option<SystemTime>, u64)>,
) -> Vec<(String, String)> {
    svg_snapshot(dir)
        .into_iter()
        .filter(|(p, v)| before.get(p) != Some(v))
        .filter_map(|(p, _)| {
            let name = p.file_name()?.to_string_lossy().into_owned();
            Some((name, std::fs::read_to_string(&p).ok()?))
        })
        .collect()
}

/// `&`, `<`, `>`, `"` escaped.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page.
pub fn render(sections: &[Section]) -> String {
    let mut o = String::new();
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    o.push_str(&format!("<title>{}</title>\n", escape(TITLE)));
    o.push_str(
        "<style>\nbody{font-family:sans-serif;margin:2em;max-width:1100px;color:#222;background:#fff}\n\
         pre{background:#f6f6f6;padding:1em;overflow-x:auto;font-size:12px;line-height:1.3}\n\
         figure{margin:1em 0}figcaption{font-size:12px;color:#555}\n\
         svg{max-width:100%;height:auto;border:1px solid #ddd}\nnav a{margin-right:1em}\n</style>\n",
    );
    o.push_str("</head>\n<body>\n");
    o.push_str(&format!("<h1>{}</h1>\n<nav>", escape(TITLE)));
    for s in sections {
        o.push_str(&format!("<a href=\"#{0}\">{0}</a>", escape(&s.name)));
    }
    o.push_str("</nav>\n<p>Every number is computed by <code>nanoservo reproduce all</code>; the tables give the paper's printed value beside ours.</p>\n");
    for s in sections {
        o.push_str(&format!(
            "<section id=\"{}\">\n<h2>{}: {}</h2>\n<pre>{}</pre>\n",
            escape(&s.name),
            escape(&s.name),
            escape(&s.title),
            escape(&s.text)
        ));
        for (name, svg) in &s.figures {
            // inline: drop an XML prolog if any, keep the <svg> element
            let body = svg.find("<svg").and_then(|i| svg.get(i..)).unwrap_or("");
            o.push_str(&format!(
                "<figure>\n{}\n<figcaption>{}</figcaption>\n</figure>\n",
                body.trim_end(),
                escape(name)
            ));
        }
        o.push_str("</section>\n");
    }
    o.push_str("</body>\n</html>\n");
    o
}

/// Writes `dir/index.html` (through a temporary file and a rename, so a reader never sees
/// half a page).
pub fn write_index(dir: &Path, sections: &[Section]) -> Result<PathBuf, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("--out {}: {e}", dir.display()))?;
    let tmp = dir.join(format!(".index.html.tmp-{}", std::process::id()));
    let dst = dir.join("index.html");
    std::fs::write(&tmp, render(sections)).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &dst).map_err(|e| format!("{}: {e}", dst.display()))?;
    Ok(dst)
}
