//! A self-contained HTML report page: inline CSS, no scripts, nothing from the network,
//! linking only files that exist beside it. Every page has a table of contents, a link
//! to the page above it (when there is one), and each figure an alt text and a caption
//! that say what it shows ([`crate::captions`]). The markup is also well-formed XML
//! (void elements closed), so that a strict parser can check it.

use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use crate::ReportError;

/// A report page: a title, an introduction, a table of headline numbers and sections of
/// text and pictures.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HtmlReport {
    /// The page title and main heading.
    pub title: String,
    /// The introduction (paragraphs separated by blank lines).
    pub intro: String,
    /// The headline numbers: `(name, value with unit)`, shown as a table in this order.
    pub headline: Vec<(String, String)>,
    /// The sections, in order.
    pub sections: Vec<HtmlSection>,
    /// The page above this one, `(text, relative path)` (for example
    /// `("the demo", "../index.html")`), linked at the top and the bottom. It may lead
    /// out of the page's directory and is not checked (the page above is usually
    /// written after this one); the page's own links are.
    pub up: Option<(String, PathBuf)>,
}

/// One section of a report page.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HtmlSection {
    /// The section heading.
    pub heading: String,
    /// The text (paragraphs separated by blank lines).
    pub text: String,
    /// The pictures (PNG), as paths relative to the report's directory; each is shown
    /// as an image, with a link to the SVG of the same stem if that file exists.
    pub images: Vec<PathBuf>,
    /// Links to other files (for example other report pages), as `(text, relative
    /// path)`; each must exist like an image.
    pub links: Vec<(String, PathBuf)>,
    /// Numbers shown as a table of `(quantity, value with unit)`, after the text.
    pub table: Vec<(String, String)>,
}

const STYLE: &str = "\
body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em;border-bottom:2px solid #ccc;padding-bottom:.2em}
h2{font-size:1.25em;margin-top:1.8em}
table{border-collapse:collapse;margin:1em 0}
th,td{border:1px solid #bbb;padding:.3em .8em;text-align:left}
th{background:#f0f0f0}
td.value{font-variant-numeric:tabular-nums}
figure{margin:1em 0}
figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.9em;color:#555}
nav.up{margin:.5em 0;font-size:.95em}
nav.toc ul{margin:.3em 0}
";

/// Escapes `&`, `<`, `>`, `"` and `'` for HTML text and attribute values.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// `text` as `<p>` paragraphs (split at blank lines), escaped.
fn paragraphs(out: &mut String, text: &str) {
    let mut para = Vec::new();
    let flush = |para: &mut Vec<&str>, out: &mut String| {
        if !para.is_empty() {
            let _ = writeln!(out, "<p>{}</p>", escape(&para.join("\n")));
            para.clear();
        }
    };
    for line in text.lines() {
        if line.trim().is_empty() {
            flush(&mut para, out);
        } else {
            para.push(line.trim_end());
        }
    }
    flush(&mut para, out);
}

/// A relative path as a URL path: `/`-separated, every byte outside the unreserved set
/// percent-encoded. Refuses absolute paths and paths leaving the directory.
fn url_of(path: &Path) -> Result<String, String> {
    let mut parts = Vec::new();
    for c in path.components() {
        match c {
            Component::Normal(s) => {
                let s = s
                    .to_str()
                    .ok_or_else(|| format!("{} is not UTF-8", path.display()))?;
                let mut enc = String::new();
                for b in s.bytes() {
                    if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.' | b'~') {
                        enc.push(char::from(b));
                    } else {
                        let _ = write!(enc, "%{b:02X}");
                    }
                }
                parts.push(enc);
            }
            Component::CurDir => {}
            _ => {
                return Err(format!(
                    "{} is not a path inside the report's directory",
                    path.display()
                ));
            }
        }
    }
    if parts.is_empty() {
        return Err(format!("{:?} names no file", path.display().to_string()));
    }
    Ok(parts.join("/"))
}

/// The URL of the page above: a relative path, which may start with `..`.
fn up_url(dir: &Path, rel: &Path) -> Result<String, ReportError> {
    let inside: PathBuf = rel
        .components()
        .skip_while(|c| matches!(c, Component::ParentDir))
        .collect();
    let ups = rel.components().count() - inside.components().count();
    let url = url_of(&inside).map_err(|reason| ReportError::Draw {
        file: dir.join("index.html").display().to_string(),
        reason,
    })?;
    Ok(format!("{}{url}", "../".repeat(ups)))
}

/// A table of `(quantity, value)` rows.
fn table(out: &mut String, class: &str, rows: &[(String, String)]) {
    let _ = write!(
        out,
        "<table class=\"{class}\">\n<thead><tr><th scope=\"col\">quantity</th>\
         <th scope=\"col\">value</th></tr></thead>\n<tbody>\n"
    );
    for (name, value) in rows {
        let _ = writeln!(
            out,
            "<tr><th scope=\"row\">{}</th><td class=\"value\">{}</td></tr>",
            escape(name),
            escape(value)
        );
    }
    out.push_str("</tbody>\n</table>\n");
}

/// Checks that `rel` names a file inside `dir`; its URL.
fn linked(dir: &Path, rel: &Path) -> Result<String, ReportError> {
    let draw = |reason: String| ReportError::Draw {
        file: dir.join("index.html").display().to_string(),
        reason,
    };
    let url = url_of(rel).map_err(draw)?;
    if !dir.join(rel).is_file() {
        return Err(ReportError::MissingFile {
            file: dir.join(rel).display().to_string(),
        });
    }
    Ok(url)
}

/// The page's HTML; every linked file checked to exist in `dir`.
fn page(report: &HtmlReport, dir: &Path) -> Result<String, ReportError> {
    let mut out = String::new();
    let title = escape(&report.title);
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\" />\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\" />\n\
         <title>{title}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n"
    );
    let up = match &report.up {
        Some((text, rel)) => Some(format!(
            "<nav class=\"up\"><a href=\"{}\">↑ {}</a></nav>\n",
            escape(&up_url(dir, rel)?),
            escape(text)
        )),
        None => None,
    };
    if let Some(up) = &up {
        out.push_str(up);
    }
    let _ = writeln!(out, "<h1>{title}</h1>");
    paragraphs(&mut out, &report.intro);
    if !report.headline.is_empty() {
        table(&mut out, "headline", &report.headline);
    }
    if !report.sections.is_empty() {
        out.push_str("<nav class=\"toc\">\n<h2>Contents</h2>\n<ul>\n");
        for (i, s) in report.sections.iter().enumerate() {
            let _ = writeln!(
                out,
                "<li><a href=\"#section-{}\">{}</a></li>",
                i + 1,
                escape(&s.heading)
            );
        }
        out.push_str("</ul>\n</nav>\n");
    }
    for (i, s) in report.sections.iter().enumerate() {
        let _ = writeln!(
            out,
            "<section id=\"section-{}\">\n<h2>{}</h2>",
            i + 1,
            escape(&s.heading)
        );
        paragraphs(&mut out, &s.text);
        if !s.table.is_empty() {
            table(&mut out, "numbers", &s.table);
        }
        if !s.links.is_empty() {
            out.push_str("<ul>\n");
            for (text, rel) in &s.links {
                let href = linked(dir, rel)?;
                let _ = writeln!(
                    out,
                    "<li><a href=\"{}\">{}</a></li>",
                    escape(&href),
                    escape(text)
                );
            }
            out.push_str("</ul>\n");
        }
        for img in &s.images {
            let src = linked(dir, img)?;
            let caption = escape(&crate::captions::caption(img));
            let _ = write!(
                out,
                "<figure>\n<img src=\"{}\" alt=\"{caption}\" />\n",
                escape(&src),
            );
            let svg = img.with_extension("svg");
            let is_svg = img
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
            if !is_svg && dir.join(&svg).is_file() {
                let href = linked(dir, &svg)?;
                let _ = writeln!(
                    out,
                    "<figcaption>{caption} (<a href=\"{}\">SVG</a>)</figcaption>",
                    escape(&href)
                );
            } else {
                let _ = writeln!(out, "<figcaption>{caption}</figcaption>");
            }
            out.push_str("</figure>\n");
        }
        out.push_str("</section>\n");
    }
    if let Some(up) = &up {
        out.push_str(up);
    }
    out.push_str("</body>\n</html>\n");
    Ok(out)
}

/// Writes `dir/index.html` for `report` (creating `dir`); returns its path. The page is
/// HTML5 with inline CSS, no scripts and no external resources; all text is escaped.
/// Each image must be a relative path to an existing file in `dir`
/// ([`ReportError::MissingFile`] otherwise, [`ReportError::Draw`] for an absolute path or
/// one leaving `dir`); nothing is written then.
pub fn write_index(report: &HtmlReport, dir: &Path) -> Result<PathBuf, ReportError> {
    let text = page(report, dir)?;
    output::create_dir_all(dir).map_err(|source| ReportError::Io {
        file: dir.display().to_string(),
        source,
    })?;
    let path = dir.join("index.html");
    std::fs::write(&path, text).map_err(|source| ReportError::Io {
        file: path.display().to_string(),
        source,
    })?;
    Ok(path)
}
