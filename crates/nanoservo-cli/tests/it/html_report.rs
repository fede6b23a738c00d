//! `nanoservo reproduce all --out DIR` writes one folder per paper (`DIR/afc-diso/`, …) with
//! figure names of one pattern, and DIR/index.html: one self-contained page with every
//! reproduction's tables and inline figures, each linked to its file; headless Chromium loads
//! and renders it.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use report::html::TITLE;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nanoservo-html-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// Headless Chromium with no network, no profile, no first-run/background activity.
fn headless(bin: &str, profile: &Path, extra: &[&str], url: &str) -> std::process::Output {
    let mut c = Command::new(bin);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .args(extra)
    .arg(url);
    c.output().unwrap()
}

/// PNG width and height from the IHDR chunk (bytes 16..24), after checking the signature.
fn png_size(b: &[u8]) -> (u32, u32) {
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

/// `<what>` of a file name: lower-case words of letters and digits joined by `_`.
fn is_what(s: &str) -> bool {
    s.split('_').all(|w| {
        !w.is_empty()
            && w.bytes()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit())
    })
}

/// The one figure-name pattern, `figNN_<what>.svg` (NN: the paper's figure number, two
/// digits) or `<what>.svg` (a figure the paper does not number, not starting with `fig`);
/// i.e. `^(fig[0-9]{2}_)?[a-z0-9]+(_[a-z0-9]+)*\.svg$` minus `fig…` names without a number.
fn is_figure_name(name: &str) -> bool {
    let Some(stem) = name.strip_suffix(".svg") else {
        return false;
    };
    match stem.strip_prefix("fig") {
        Some(rest) => {
            let b = rest.as_bytes();
            b.len() > 3
                && b[..2].iter().all(u8::is_ascii_digit)
                && b[2] == b'_'
                && is_what(&rest[3..])
        }
        None => is_what(stem),
    }
}

#[test]
fn figure_name_pattern_rejects_the_old_names() {
    for ok in [
        "fig05_base_loop.svg",
        "fig04_tyd_gamma.svg",
        "fig10_step_1000um.svg",
        "fig03_loop.svg",
        "convergence.svg",
        "adaptive.svg",
    ] {
        assert!(is_figure_name(ok), "{ok}");
    }
    for bad in [
        "fig3_loop.svg",
        "fig_adaptive.svg",
        "fig4.svg",
        "fig05.svg",
        "fig05_.svg",
        "fig123_x.svg",
        "Fig05_x.svg",
        "fig05-x.svg",
        "loop.csv",
    ] {
        assert!(!is_figure_name(bad), "{bad}");
    }
}

/// The names of the entries of `dir`, sorted, split into (folders, files).
fn entries(dir: &Path) -> (Vec<String>, Vec<String>) {
    let (mut dirs, mut files) = (Vec::new(), Vec::new());
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        if e.path().is_dir() {
            dirs.push(name);
        } else {
            files.push(name);
        }
    }
    dirs.sort();
    files.sort();
    (dirs, files)
}

/// The layout of `reproduce all --out DIR`: `index.html` and one folder per paper, named by
/// the registry; in each, figures of the one pattern and CSV traces `<what>.csv`, no paper
/// prefix in a name (`miic/convergence.svg`, not `miic_convergence.svg`); `index.html` links
/// exactly the SVG files that exist, each inside its paper's section.
fn check_layout(out: &Path, page: &str) {
    let (dirs, files) = entries(out);
    assert_eq!(dirs, ["afc-diso", "dcf", "hysteresis", "miic"]);
    let mut registry: Vec<&str> = papers::REGISTRY.iter().map(|r| r.name).collect();
    registry.sort_unstable();
    assert_eq!(dirs, registry);
    assert_eq!(files, ["index.html"]);
    let mut on_disk = Vec::new();
    for paper in &dirs {
        let (sub, files) = entries(&out.join(paper));
        assert!(sub.is_empty(), "{paper}/ has folders {sub:?}");
        let prefix = format!("{}_", paper.split('-').next().unwrap());
        let mut svgs = 0;
        for f in files {
            assert!(!f.starts_with(&prefix), "{paper}/{f}: paper prefix");
            match f.strip_suffix(".csv") {
                Some(what) => assert!(is_what(what), "{paper}/{f}"),
                None => {
                    assert!(is_figure_name(&f), "{paper}/{f} breaks the name pattern");
                    svgs += 1;
                    on_disk.push(format!("{paper}/{f}"));
                }
            }
        }
        assert!(svgs > 0, "{paper}/ has no figure");
    }
    on_disk.sort();
    // every href="….svg" of the page, and the section each sits in
    let mut linked = Vec::new();
    for (i, _) in page.match_indices("href=\"") {
        let target = &page[i + 6..];
        let target = &target[..target.find('"').unwrap()];
        if target.ends_with(".svg") {
            let section = page[..i].rfind("<section id=\"").unwrap();
            let id = &page[section + 13..];
            let id = &id[..id.find('"').unwrap()];
            assert!(
                target.starts_with(&format!("{id}/")),
                "{target} linked from section {id}"
            );
            linked.push(target.to_string());
        }
    }
    linked.sort();
    assert_eq!(linked, on_disk, "index.html links vs SVG files on disk");
}

#[test]
fn reproduce_all_writes_a_self_contained_index_html_that_chromium_renders() {
    let out = tmp("all");
    let o = Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(["reproduce", "all", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    // one section per registered reproduction, each with its tables and at least one figure
    for r in papers::REGISTRY {
        let start = page
            .find(&format!("<section id=\"{}\">", r.name))
            .unwrap_or_else(|| panic!("{} missing", r.name));
        let end = page[start..].find("</section>").unwrap() + start;
        let sec = &page[start..end];
        assert!(
            sec.contains("<pre>") && sec.contains("<svg"),
            "{}: no table or figure",
            r.name
        );
    }
    // self-contained: no external resources (the only URL is the SVG namespace)
    for bad in ["src=", "<link", "<script", "url(", "@import"] {
        assert!(
            !page.contains(bad),
            "page references external content: {bad}"
        );
    }
    assert!(page.contains(&format!("<title>{TITLE}</title>")));
    check_layout(&out, &page);

    let Some(bin) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs chromium for the rendering check"
        );
        eprintln!("note: chromium not found; the headless rendering check is skipped (apt-get install -y chromium)");
        let _ = std::fs::remove_dir_all(&out);
        return;
    };
    let url = format!("file://{}", out.join("index.html").display());
    // the DOM after load has the expected title
    let profile = tmp("profile-dom");
    std::fs::create_dir_all(&profile).unwrap();
    let dom = headless(bin, &profile, &["--dump-dom"], &url);
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert!(
        dom.contains(&format!("<title>{TITLE}</title>")),
        "title missing from the rendered DOM"
    );
    assert!(dom.matches("<svg").count() >= papers::REGISTRY.len());
    // a screenshot of the page and one of a blank page of the same size
    let shot = |name: &str, url: &str| {
        let p = tmp(&format!("profile-{name}"));
        std::fs::create_dir_all(&p).unwrap();
        let png = out.join(format!("{name}.png"));
        let o = headless(
            bin,
            &p,
            &[
                &format!("--screenshot={}", png.display()),
                "--window-size=1200,3000",
            ],
            url,
        );
        assert!(
            png.is_file(),
            "no screenshot: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let _ = std::fs::remove_dir_all(&p);
        std::fs::read(png).unwrap()
    };
    let page_png = shot("page", &url);
    let blank_png = shot("blank", "about:blank");
    assert_eq!(png_size(&page_png), (1200, 3000));
    // Non-blank: a uniform page deflates to almost nothing; text, tables and plots do not. The
    // rendered page must be at least 5x the blank one's compressed size.
    assert!(
        page_png.len() >= 5 * blank_png.len(),
        "page PNG {} bytes vs blank {} bytes: the page looks blank",
        page_png.len(),
        blank_png.len()
    );
    eprintln!(
        "index.html rendered: {} bytes PNG (blank: {} bytes)",
        page_png.len(),
        blank_png.len()
    );
    let _ = std::fs::remove_dir_all(&profile);
    let _ = std::fs::remove_dir_all(&out);
}
