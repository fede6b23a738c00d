//! What nanoservo's commands show and write, independent of what they compute: plain-text
//! tables that fit 120 columns ([`table`]), SVG figures ([`svg`]), the self-contained HTML page
//! of `reproduce all --out DIR` ([`html`]), and output folders written all or nothing
//! ([`staging`], with [`staging::OutputError`], the error of every output file). Nothing here
//! knows a plant, a controller or a paper.

pub mod html;
pub mod staging;
pub mod svg;
pub mod table;
