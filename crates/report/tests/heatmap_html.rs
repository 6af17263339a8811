//! Heatmaps (colour scales as data; PNG and SVG files of the requested size,
//! deterministic, blanks left undrawn, bad grids refused) and the HTML report page
//! (self-contained, escaped, linking only files that exist).

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::{Path, PathBuf};

use report::{
    HtmlReport, HtmlSection, Palette, ReportError, render_heatmap, render_png, write_index,
};

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("report-heatmap-html-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 24, "PNG too short");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

/// The width and height attributes of the root `<svg>` element.
fn svg_size(text: &str) -> (u32, u32) {
    let mut t = text.trim_start();
    if t.starts_with("<?xml") {
        t = t[t.find("?>").unwrap() + 2..].trim_start();
    }
    assert!(t.starts_with("<svg"), "{}", &t[..t.len().min(80)]);
    let tag = &t[..t.find('>').unwrap()];
    let attr = |name: &str| -> u32 {
        let key = format!(" {name}=\"");
        let at = tag
            .find(&key)
            .unwrap_or_else(|| panic!("no {name} in {tag}"))
            + key.len();
        tag[at..at + tag[at..].find('"').unwrap()].parse().unwrap()
    };
    assert!(text.trim_end().ends_with("</svg>"), "unterminated SVG");
    (attr("width"), attr("height"))
}

/// A `nx` × `ny` grid of a smooth field with a blank disc, like a reachability map.
fn field(nx: usize, ny: usize, palette: Palette) -> report::Heatmap {
    let (x0, dx, y0, dy) = (-0.25, 0.005, -0.1, 0.004);
    let mut values = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            let (x, y) = (x0 + dx * ix as f64, y0 + dy * iy as f64);
            let r = (x * x + y * y).sqrt();
            values.push(if r < 0.05 {
                None
            } else {
                Some((8.0 * x).sin() * (5.0 * y).cos() + 0.3 * r)
            });
        }
    }
    report::Heatmap {
        title: "reachability, x-z plane".into(),
        x_label: "x [m]".into(),
        y_label: "z [m]".into(),
        x0,
        dx,
        nx,
        y0,
        dy,
        ny,
        values,
        value_label: "reachability index".into(),
        range: None,
        palette,
        equal_aspect: true,
        ..Default::default()
    }
}

fn small(values: Vec<Option<f64>>, nx: usize, ny: usize) -> report::Heatmap {
    report::Heatmap {
        title: "small".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        x0: 0.0,
        dx: 1.0,
        nx,
        y0: 0.0,
        dy: 1.0,
        ny,
        values,
        value_label: "v".into(),
        range: Some((0.0, 1.0)),
        palette: Palette::Sequential,
        equal_aspect: false,
        ..Default::default()
    }
}

fn luminance((r, g, b): (u8, u8, u8)) -> f64 {
    0.2126 * f64::from(r) + 0.7152 * f64::from(g) + 0.0722 * f64::from(b)
}

#[test]
fn heatmaps_render_to_a_png_and_an_svg_of_the_requested_size() {
    let dir = scratch("sizes");
    for (i, (h, size)) in [
        (field(100, 170, Palette::Sequential), (900, 700)),
        (field(40, 30, Palette::Diverging), (640, 480)),
        (
            report::Heatmap {
                equal_aspect: false,
                ..field(7, 3, Palette::Sequential)
            },
            (801, 333),
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let stem = dir.join("nested").join(format!("map{i}"));
        let [png, svg] = render_heatmap(&h, &stem, size).unwrap();
        assert_eq!(png, dir.join("nested").join(format!("map{i}.png")));
        assert_eq!(svg, dir.join("nested").join(format!("map{i}.svg")));
        assert_eq!(png_size(&std::fs::read(&png).unwrap()), size);
        let text = String::from_utf8(std::fs::read(&svg).unwrap()).unwrap();
        assert_eq!(svg_size(&text), size);
        assert!(text.contains(&h.title), "the SVG holds the title");
        assert!(
            text.contains(&h.value_label),
            "the SVG holds the bar caption"
        );
        assert!(text.contains(&h.x_label) && text.contains(&h.y_label));
    }
}

#[test]
fn heatmap_rendering_is_deterministic() {
    let dir = scratch("deterministic");
    let h = field(60, 50, Palette::Sequential);
    let [a_png, a_svg] = render_heatmap(&h, &dir.join("a"), (700, 500)).unwrap();
    let [b_png, b_svg] = render_heatmap(&h, &dir.join("b"), (700, 500)).unwrap();
    assert_eq!(
        std::fs::read(&a_png).unwrap(),
        std::fs::read(&b_png).unwrap()
    );
    assert_eq!(
        std::fs::read(&a_svg).unwrap(),
        std::fs::read(&b_svg).unwrap()
    );
    // And over an existing file.
    let [c_png, c_svg] = render_heatmap(&h, &dir.join("a"), (700, 500)).unwrap();
    assert_eq!(std::fs::read(c_png).unwrap(), std::fs::read(b_png).unwrap());
    assert_eq!(std::fs::read(c_svg).unwrap(), std::fs::read(b_svg).unwrap());
}

#[test]
fn the_sequential_scale_grows_in_luminance_and_clamps_at_its_ends() {
    let h = small(vec![Some(0.0)], 1, 1);
    assert_eq!(h.value_range(), (0.0, 1.0));
    let n = 1000;
    let colors: Vec<_> = (0..=n).map(|i| h.color_of(i as f64 / n as f64)).collect();
    for (i, w) in colors.windows(2).enumerate() {
        // In steps of 1/1000, rounding each channel to 8 bits may darken a neighbour by
        // less than half a level (the weights sum to 1), never more.
        assert!(
            luminance(w[1]) > luminance(w[0]) - 0.5,
            "step {i}: {:?} -> {:?}",
            w[0],
            w[1]
        );
    }
    // In steps of 1/64, strictly brighter.
    let coarse: Vec<_> = (0..=64).map(|i| h.color_of(f64::from(i) / 64.0)).collect();
    for (i, w) in coarse.windows(2).enumerate() {
        assert!(
            luminance(w[1]) > luminance(w[0]),
            "step {i}: {:?} -> {:?}",
            w[0],
            w[1]
        );
    }
    let (lo, hi) = (colors[0], colors[n]);
    assert!(luminance(hi) - luminance(lo) > 150.0, "{lo:?} .. {hi:?}");
    // Out of range: the nearer end. Deterministic.
    assert_eq!(h.color_of(-5.0), lo);
    assert_eq!(h.color_of(7.0), hi);
    assert_eq!(h.color_of(0.37), h.color_of(0.37));
    // The scale follows the range.
    let shifted = report::Heatmap {
        range: Some((10.0, 20.0)),
        ..h.clone()
    };
    assert_eq!(shifted.color_of(15.0), h.color_of(0.5));
    // Non-finite: white (never drawn anyway).
    assert_eq!(h.color_of(f64::NAN), (255, 255, 255));
}

#[test]
fn the_diverging_scale_is_white_at_zero_blue_below_red_above() {
    let h = report::Heatmap {
        palette: Palette::Diverging,
        range: None,
        ..small(vec![Some(-2.0), Some(0.5), None, Some(1.0)], 2, 2)
    };
    // Symmetric about 0, the larger magnitude.
    assert_eq!(h.value_range(), (-2.0, 2.0));
    assert_eq!(h.color_of(0.0), (255, 255, 255));
    let blue = h.color_of(-2.0);
    let red = h.color_of(2.0);
    assert!(blue.2 > blue.0 + 80, "{blue:?}");
    assert!(red.0 > red.2 + 80, "{red:?}");
    // Farther from 0: darker, on both sides, and symmetric in luminance steps.
    for k in 0..20 {
        let (a, b) = (k as f64 / 10.0, (k + 1) as f64 / 10.0);
        assert!(luminance(h.color_of(b)) <= luminance(h.color_of(a)));
        assert!(luminance(h.color_of(-b)) <= luminance(h.color_of(-a)));
    }
    // Centred on 0 even for a lopsided fixed range.
    let lopsided = report::Heatmap {
        range: Some((-1.0, 4.0)),
        ..h.clone()
    };
    assert_eq!(lopsided.value_range(), (-1.0, 4.0));
    assert_eq!(lopsided.color_of(0.0), (255, 255, 255));
    assert_eq!(lopsided.color_of(4.0), red);
}

#[test]
fn value_ranges_fit_the_data_and_widen_when_flat_or_empty() {
    let mut h = small(vec![Some(3.0), None, Some(-1.0), Some(f64::NAN)], 2, 2);
    h.range = None;
    assert_eq!(h.value_range(), (-1.0, 3.0));
    h.range = Some((5.0, 2.0));
    assert_eq!(h.value_range(), (2.0, 5.0), "ends put in order");
    h.range = Some((2.0, 2.0));
    assert_eq!(h.value_range(), (1.5, 2.5));
    let flat = report::Heatmap {
        range: None,
        ..small(vec![Some(4.0), Some(4.0)], 2, 1)
    };
    assert_eq!(flat.value_range(), (3.5, 4.5));
    let empty = report::Heatmap {
        range: None,
        ..small(vec![None, None], 2, 1)
    };
    assert_eq!(empty.value_range(), (0.0, 1.0));
    let (lo, hi) = empty.value_range();
    assert!(lo < hi);
}

fn count(text: &str, needle: &str) -> usize {
    text.matches(needle).count()
}

#[test]
fn blank_cells_are_not_drawn() {
    let dir = scratch("blanks");
    let size = (500, 300);
    let none = small(vec![None, None], 2, 1);
    let one = small(vec![Some(0.8), None], 2, 1);
    let both = small(vec![Some(0.8), Some(0.2)], 2, 1);
    let [none_png, none_svg] = render_heatmap(&none, &dir.join("none"), size).unwrap();
    let [one_png, one_svg] = render_heatmap(&one, &dir.join("one"), size).unwrap();
    let [_, both_svg] = render_heatmap(&both, &dir.join("both"), size).unwrap();
    assert_ne!(
        std::fs::read(&none_png).unwrap(),
        std::fs::read(&one_png).unwrap(),
        "a drawn cell changes the picture"
    );
    let none_svg = std::fs::read_to_string(none_svg).unwrap();
    let one_svg = std::fs::read_to_string(one_svg).unwrap();
    let both_svg = std::fs::read_to_string(both_svg).unwrap();
    // Same fixed range, so everything else is the same: one rectangle per drawn cell.
    assert_eq!(count(&one_svg, "<rect"), count(&none_svg, "<rect") + 1);
    assert_eq!(count(&both_svg, "<rect"), count(&none_svg, "<rect") + 2);
    // The drawn cell has the colour of its value.
    let (r, g, b) = one.color_of(0.8);
    let hex = format!("#{r:02X}{g:02X}{b:02X}");
    assert!(
        count(&one_svg, &hex) > count(&none_svg, &hex),
        "{hex} is drawn once more for the cell"
    );
}

#[test]
fn bad_grids_are_refused_without_writing() {
    let dir = scratch("bad");
    let short = small(vec![Some(1.0); 5], 2, 3);
    match render_heatmap(&short, &dir.join("short"), (400, 300)) {
        Err(ReportError::Draw { reason, .. }) => {
            assert!(reason.contains('5') && reason.contains('6'), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    assert!(!dir.join("short.png").exists() && !dir.join("short.svg").exists());
    for h in [
        report::Heatmap {
            dx: 0.0,
            ..small(vec![Some(1.0)], 1, 1)
        },
        report::Heatmap {
            dy: -1.0,
            ..small(vec![Some(1.0)], 1, 1)
        },
        report::Heatmap {
            x0: f64::NAN,
            ..small(vec![Some(1.0)], 1, 1)
        },
        report::Heatmap {
            range: Some((0.0, f64::INFINITY)),
            ..small(vec![Some(1.0)], 1, 1)
        },
        report::Heatmap {
            nx: usize::MAX,
            ny: 2,
            ..small(vec![], 1, 1)
        },
    ] {
        let r = render_heatmap(&h, &dir.join("bad"), (400, 300));
        assert!(matches!(r, Err(ReportError::Draw { .. })), "{r:?}");
    }
    // An empty grid is fine: axes and bar only.
    let empty = small(vec![], 0, 0);
    render_heatmap(&empty, &dir.join("empty"), (400, 300)).unwrap();
    // A small picture does not panic.
    render_heatmap(
        &field(10, 10, Palette::Sequential),
        &dir.join("tiny"),
        (200, 120),
    )
    .unwrap();
}

#[test]
fn a_map_sized_heatmap_renders_both_files() {
    // The size of the default workspace map (its speed is measured by benches, not here).
    let dir = scratch("speed");
    let h = field(100, 170, Palette::Sequential);
    let [png, svg] = render_heatmap(&h, &dir.join("map"), (900, 700)).unwrap();
    assert!(std::fs::metadata(png).unwrap().len() > 1000);
    // One <rect> per drawn (non-blank) cell at least.
    let drawn = h.values.iter().filter(|v| v.is_some()).count();
    let text = std::fs::read_to_string(svg).unwrap();
    assert!(
        text.matches("<rect").count() >= drawn,
        "{} rects for {drawn} cells",
        text.matches("<rect").count()
    );
}

// ---------------------------------------------------------------------------------------
// The HTML page

/// Every value of `attr="…"` in `html`.
fn attr_values(html: &str, attr: &str) -> Vec<String> {
    let key = format!(" {attr}=\"");
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(at) = rest.find(&key) {
        let v = &rest[at + key.len()..];
        let end = v.find('"').unwrap();
        out.push(v[..end].to_string());
        rest = &v[end..];
    }
    out
}

/// A URL path back to a relative file path (percent-decoding; `&amp;` unescaped first).
fn url_to_path(url: &str) -> PathBuf {
    let url = url.replace("&amp;", "&");
    let bytes = url.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).unwrap();
            out.push(u8::from_str_radix(hex, 16).unwrap());
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    PathBuf::from(String::from_utf8(out).unwrap())
}

/// A report directory with a heatmap (PNG + SVG), a PNG without SVG (in a subfolder,
/// with a space in its name) and the report referring to them.
fn report_dir(name: &str) -> (PathBuf, HtmlReport) {
    let dir = scratch(name);
    render_heatmap(
        &field(30, 40, Palette::Sequential),
        &dir.join("reach"),
        (600, 450),
    )
    .unwrap();
    let chart = report::Chart {
        title: "line".into(),
        x_label: "t [s]".into(),
        y_label: "q [rad]".into(),
        series: vec![report::Series {
            name: "q".into(),
            points: vec![(0.0, 0.0), (1.0, 1.0)],
            style: report::SeriesStyle::Line,
            color: 0,
        }],
        y_range: None,
        equal_aspect: false,
        ..Default::default()
    };
    render_png(&chart, &dir.join("plots").join("joint q.png"), (400, 300)).unwrap();
    let report = HtmlReport {
        title: "Workspace <report> & \"notes\" 'x'".into(),
        intro: "First paragraph: a < b & c > d.\n\nSecond paragraph.".into(),
        headline: vec![
            ("reach".into(), "0.312 m".into()),
            ("cycle <time>".into(), "12.5 s".into()),
        ],
        sections: vec![
            HtmlSection {
                heading: "Reachability & dexterity".into(),
                text: "The map <b>is</b> \"sampled\".".into(),
                images: vec![PathBuf::from("reach.png")],
                links: vec![(
                    "the joints' page".into(),
                    PathBuf::from("plots/joint q.png"),
                )],
                ..Default::default()
            },
            HtmlSection {
                heading: "Joints".into(),
                text: String::new(),
                images: vec![PathBuf::from("plots/joint q.png")],
                links: Vec::new(),
                ..Default::default()
            },
        ],
        ..Default::default()
    };
    (dir, report)
}

#[test]
fn the_page_links_only_existing_files_and_the_svg_beside_a_png() {
    let (dir, report) = report_dir("links");
    let index = write_index(&report, &dir).unwrap();
    assert_eq!(index, dir.join("index.html"));
    let html = std::fs::read_to_string(&index).unwrap();
    assert!(
        html.starts_with("<!DOCTYPE html>\n<html lang=\"en\">"),
        "{html}"
    );
    assert!(html.contains("<meta charset=\"utf-8\" />"));
    assert!(html.trim_end().ends_with("</html>"));
    let srcs = attr_values(&html, "src");
    // The table of contents links the sections.
    let (toc, hrefs): (Vec<String>, Vec<String>) = attr_values(&html, "href")
        .into_iter()
        .partition(|h| h.starts_with('#'));
    assert_eq!(toc, ["#section-1", "#section-2"]);
    for id in &toc {
        assert!(html.contains(&format!("id=\"{}\"", &id[1..])), "{id}");
    }
    assert_eq!(srcs, ["reach.png", "plots/joint%20q.png"]);
    assert_eq!(
        hrefs,
        ["plots/joint%20q.png", "reach.svg"],
        "the section's link, and the SVG link only where an SVG exists"
    );
    assert!(html.contains("<a href=\"plots/joint%20q.png\">the joints&#39; page</a>"));
    for url in srcs.iter().chain(&hrefs) {
        let p = url_to_path(url);
        assert!(p.is_relative(), "{url}");
        assert!(
            dir.join(&p).is_file(),
            "{url} -> {}",
            dir.join(&p).display()
        );
    }
    assert_eq!(count(&html, "<img "), 2);
    assert_eq!(count(&html, "<section"), 2);
    // The headline table, in order.
    let reach = html.find("<th scope=\"row\">reach</th><td class=\"value\">0.312 m</td>");
    let cycle =
        html.find("<th scope=\"row\">cycle &lt;time&gt;</th><td class=\"value\">12.5 s</td>");
    assert!(
        reach.is_some() && cycle.is_some() && reach < cycle,
        "{html}"
    );
}

#[test]
fn the_page_is_self_contained_and_escapes_all_text() {
    let (dir, report) = report_dir("escape");
    let html = std::fs::read_to_string(write_index(&report, &dir).unwrap()).unwrap();
    let lower = html.to_ascii_lowercase();
    for banned in [
        "http",
        "<script",
        "<link",
        "@import",
        "url(",
        "@font-face",
        "//",
    ] {
        assert!(!lower.contains(banned), "{banned} in the page");
    }
    assert!(html.contains("<style>"), "inline CSS");
    assert!(
        html.contains(
            "<title>Workspace &lt;report&gt; &amp; &quot;notes&quot; &#39;x&#39;</title>"
        )
    );
    assert!(html.contains("<h1>Workspace &lt;report&gt; &amp; &quot;notes&quot; &#39;x&#39;</h1>"));
    assert!(
        html.contains("<p>First paragraph: a &lt; b &amp; c &gt; d.</p>\n<p>Second paragraph.</p>")
    );
    assert!(html.contains("<h2>Reachability &amp; dexterity</h2>"));
    assert!(html.contains("The map &lt;b&gt;is&lt;/b&gt; &quot;sampled&quot;."));
    assert!(!html.contains("<b>"));
    // Outside tags, no raw quote or apostrophe survives from the text.
    let mut in_tag = false;
    for c in html.chars() {
        match c {
            '<' => in_tag = true,
            '>' => in_tag = false,
            '"' | '\'' if !in_tag => panic!("raw {c} in text"),
            _ => {}
        }
    }
}

#[test]
fn a_page_linking_a_missing_file_is_refused_and_not_written() {
    let (dir, mut report) = report_dir("missing");
    report.sections[1].images.push(PathBuf::from("nowhere.png"));
    match write_index(&report, &dir) {
        Err(ReportError::MissingFile { file }) => assert!(file.contains("nowhere.png"), "{file}"),
        other => panic!("{other:?}"),
    }
    assert!(!dir.join("index.html").exists());
    // A link to a missing page likewise.
    report.sections[1].images.clear();
    report.sections[1]
        .links
        .push(("elsewhere".into(), PathBuf::from("sub/index.html")));
    assert!(matches!(
        write_index(&report, &dir),
        Err(ReportError::MissingFile { .. })
    ));
    report.sections[1].links.clear();
    // A directory is not a file.
    report.sections[1].images = vec![PathBuf::from("plots")];
    assert!(matches!(
        write_index(&report, &dir),
        Err(ReportError::MissingFile { .. })
    ));
    // Paths outside the directory are refused even when the file exists.
    let outside = dir.join("reach.png");
    for bad in [
        outside,
        PathBuf::from("../missing/reach.png"),
        PathBuf::new(),
    ] {
        report.sections[1].images = vec![bad.clone()];
        let r = write_index(&report, &dir);
        assert!(matches!(r, Err(ReportError::Draw { .. })), "{bad:?}: {r:?}");
    }
    assert!(!dir.join("index.html").exists());
    // Fixed, it is written; "./" is fine.
    report.sections[1].images = vec![PathBuf::from("./plots/joint q.png")];
    write_index(&report, &dir).unwrap();
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("src=\"plots/joint%20q.png\""));
}

#[test]
fn the_page_is_well_formed_with_contents_a_way_up_tables_and_described_figures() {
    let (dir, mut report) = report_dir("structure");
    report.up = Some(("the demo".into(), PathBuf::from("../index.html")));
    report.sections[1].table = vec![("cycle time".into(), "35.086 s".into())];
    let html = std::fs::read_to_string(write_index(&report, &dir).unwrap()).unwrap();
    // Well-formed as XML too: every element closed, every attribute quoted.
    let doc = roxmltree::Document::parse_with_options(
        &html,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}: {html}"));
    let all = |tag: &str| -> Vec<roxmltree::Node<'_, '_>> {
        doc.descendants().filter(|n| n.has_tag_name(tag)).collect()
    };
    // The way up, at the top and at the bottom.
    let up: Vec<_> = all("nav")
        .into_iter()
        .filter(|n| n.attribute("class") == Some("up"))
        .collect();
    assert_eq!(up.len(), 2);
    for n in &up {
        let a = n.children().find(|c| c.has_tag_name("a")).unwrap();
        assert_eq!(a.attribute("href"), Some("../index.html"));
        assert!(a.text().unwrap_or_default().contains("the demo"));
    }
    // The contents list every section by its heading, and each anchor exists.
    let toc = all("nav")
        .into_iter()
        .find(|n| n.attribute("class") == Some("toc"))
        .unwrap();
    let entries: Vec<(String, String)> = toc
        .descendants()
        .filter(|n| n.has_tag_name("a"))
        .map(|a| {
            (
                a.attribute("href").unwrap().to_string(),
                a.text().unwrap().to_string(),
            )
        })
        .collect();
    let sections = all("section");
    assert_eq!(entries.len(), sections.len());
    for ((href, text), s) in entries.iter().zip(&sections) {
        assert_eq!(Some(&href[1..]), s.attribute("id"));
        let h2 = s.children().find(|c| c.has_tag_name("h2")).unwrap();
        assert_eq!(h2.text(), Some(text.as_str()));
    }
    // The section's numbers are a table of their own.
    let tables = all("table");
    assert_eq!(tables.len(), 2, "the headline and the section's numbers");
    assert!(
        sections[1]
            .descendants()
            .any(|n| n.text() == Some("35.086 s"))
    );
    // Every figure's alt text and caption say what it shows.
    for img in all("img") {
        let alt = img.attribute("alt").unwrap();
        let src = img.attribute("src").unwrap();
        assert!(!alt.is_empty(), "{src}");
        let caption = img
            .parent()
            .unwrap()
            .children()
            .find(|c| c.has_tag_name("figcaption"))
            .unwrap();
        assert!(caption.text().unwrap_or_default().starts_with(alt), "{src}");
    }
}

#[test]
fn an_empty_report_is_a_valid_page() {
    let dir = scratch("empty-report");
    let html = std::fs::read_to_string(
        write_index(
            &HtmlReport {
                title: "empty".into(),
                ..HtmlReport::default()
            },
            &dir.join("new"),
        )
        .unwrap(),
    )
    .unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("<table"), "no headline, no table");
    assert!(html.contains("<h1>empty</h1>"));
}

#[test]
fn a_categorical_grid_has_a_legend_of_its_categories_and_the_axes_crop_to_what_is_drawn() {
    let dir = scratch("categories");
    // A 10 × 10 grid whose drawn cells are a 3 × 2 block; 2 is no category (blank).
    let mut values = vec![None; 100];
    for iy in 4..6 {
        for ix in 6..9 {
            values[iy * 10 + ix] = Some(if ix == 6 { 0.0 } else { 1.0 });
        }
    }
    values[0] = Some(2.0);
    let h = report::Heatmap {
        categories: vec![
            report::Category {
                value: 1.0,
                name: "reachable".into(),
                color: (33, 145, 140),
            },
            report::Category {
                value: 0.0,
                name: "not reachable".into(),
                color: (225, 225, 225),
            },
        ],
        ..small(values, 10, 10)
    };
    let ((x0, x1), (y0, y1)) = h.extent();
    // Cells 6..8 (edges 5.5..8.5) and 4..5 (edges 3.5..5.5), with 4 % margins.
    assert!(
        (x0 - (5.5 - 0.12)).abs() < 1e-9 && (x1 - (8.5 + 0.12)).abs() < 1e-9,
        "{x0} {x1}"
    );
    assert!(
        (y0 - (3.5 - 0.08)).abs() < 1e-9 && (y1 - (5.5 + 0.08)).abs() < 1e-9,
        "{y0} {y1}"
    );
    let [_, svg] = render_heatmap(&h, &dir.join("mask"), (600, 400)).unwrap();
    let text = std::fs::read_to_string(svg).unwrap();
    for (name, hex) in [("reachable", "#21918C"), ("not reachable", "#E1E1E1")] {
        assert!(
            text.lines().any(|l| l.trim() == name),
            "{name} is not in the legend"
        );
        // The cells and the legend's swatch.
        assert!(count(&text, hex) >= 2, "{hex}");
    }
    // No colour bar: no band of the sequential scale (0.9 is no category's colour).
    let (r, g, b) = report::Heatmap {
        categories: Vec::new(),
        ..h.clone()
    }
    .color_of(0.9);
    assert_eq!(count(&text, &format!("#{r:02X}{g:02X}{b:02X}")), 0);
}
