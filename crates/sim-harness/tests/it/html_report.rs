//! `nanoservo reproduce all --out DIR` writes DIR/index.html: one self-contained page with
//! every reproduction's tables and inline figures; headless Chromium loads and renders it.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use sim_harness::html::TITLE;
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
    for r in sim_harness::scenarios::REGISTRY {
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
    assert!(dom.matches("<svg").count() >= sim_harness::scenarios::REGISTRY.len());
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
