//! `reproduce all --out DIR` also writes `DIR/index.html`: one self-contained page (no
//! network, no scripts) with, per reproduction, its paper-vs-ours tables (the text report)
//! and its figures, the SVG files the reproduction wrote into its folder `DIR/NAME/`
//! (`papers::Reproduction::folder`), inlined, each captioned with a link to its
//! file (`afc-diso/fig05_base_loop.svg`).

use crate::staging::OutputError;
use std::path::{Path, PathBuf};

/// The page title (also checked by the headless-browser test).
pub const TITLE: &str = "nanoservo: paper reproductions";

/// One reproduction on the page.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// registry name (`afc-diso`, …): the anchor, and the sub-folder of `DIR` holding its files
    pub name: String,
    /// what it reproduces
    pub title: String,
    /// the text report (paper vs ours tables)
    pub text: String,
    /// `(file name in the folder, SVG text)` of its figures, by file name
    pub figures: Vec<(String, String)>,
}

/// Every `*.svg` of `folder` (one reproduction's folder, freshly written), read and sorted by
/// file name; none if the folder does not exist.
pub fn figures(folder: &Path) -> Vec<(String, String)> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(folder)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .filter_map(|p| {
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
            "<section id=\"{0}\">\n<h2>{0}: {1}</h2>\n<p>Files (figures, CSV traces): \
             <a href=\"{0}/\">{0}/</a></p>\n<pre>{2}</pre>\n",
            escape(&s.name),
            escape(&s.title),
            escape(&s.text)
        ));
        for (name, svg) in &s.figures {
            // inline: drop an XML prolog if any, keep the <svg> element
            let body = svg.find("<svg").and_then(|i| svg.get(i..)).unwrap_or("");
            let file = escape(&format!("{}/{name}", s.name));
            o.push_str(&format!(
                "<figure>\n{}\n<figcaption><a href=\"{file}\">{file}</a></figcaption>\n</figure>\n",
                body.trim_end(),
            ));
        }
        o.push_str("</section>\n");
    }
    o.push_str("</body>\n</html>\n");
    o
}

/// Writes `dir/index.html` (through a temporary file and a rename, so a reader never sees
/// half a page).
pub fn write_index(dir: &Path, sections: &[Section]) -> Result<PathBuf, OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::CreateOut {
        dir: dir.to_path_buf(),
        source,
    })?;
    let tmp = dir.join(format!(".index.html.tmp-{}", std::process::id()));
    let dst = dir.join("index.html");
    std::fs::write(&tmp, render(sections)).map_err(|source| OutputError::Io {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, &dst).map_err(|source| OutputError::Io {
        path: dst.clone(),
        source,
    })?;
    Ok(dst)
}
