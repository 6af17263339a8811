//! Charts as data (the inputs and tool-path charts of a program hold exactly its keyframes
//! and trace samples) and their rendering to PNG and SVG files of the requested size,
//! deterministically, for degenerate charts too, with I/O failures as errors.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::path::{Path, PathBuf};

use arm::{Arm, Servo};
use program::{Program, Trace};
use report::{
    Chart, PathView, ReportError, Series, SeriesStyle, inputs_chart, render, render_png,
    render_svg, side_view_chart, top_view_chart,
};

fn stacking() -> Program {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/stacking.csv");
    Program::read(&path, &Arm::nominal()).unwrap()
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("report-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_inputs_chart_holds_every_keyframe_of_every_servo() {
    let p = stacking();
    let c = inputs_chart(&p, "stacking");
    assert_eq!(c.series.len(), 6);
    assert!(c.title.starts_with("stacking"), "{}", c.title);
    // The y axis is fitted to the inputs used (with margins), not the whole 0..255.
    assert_eq!(c.y_range, None);
    let lo = p.keyframes.iter().flat_map(|k| k.ticks).min().unwrap();
    let hi = p.keyframes.iter().flat_map(|k| k.ticks).max().unwrap();
    let (_, (y0, y1)) = c.bounds();
    let pad = 0.04 * f64::from(hi - lo);
    assert!((y0 - (f64::from(lo) - pad)).abs() < 1e-9, "{y0} vs {lo}");
    assert!((y1 - (f64::from(hi) + pad)).abs() < 1e-9, "{y1} vs {hi}");
    for (i, s) in c.series.iter().enumerate() {
        let want: Vec<(f64, f64)> = p
            .keyframes
            .iter()
            .map(|k| (k.time_s, f64::from(k.ticks[i])))
            .collect();
        assert_eq!(s.points, want, "series {i}");
        assert!(s.name.contains(Servo::ALL[i].name()), "{}", s.name);
        assert_eq!(s.style, SeriesStyle::Line);
    }
    // Distinct colours.
    let mut colors: Vec<usize> = c.series.iter().map(|s| s.color).collect();
    colors.sort_unstable();
    colors.dedup();
    assert_eq!(colors.len(), 6);
}

#[test]
fn the_path_charts_hold_the_trace_and_the_keyframes() {
    let arm = Arm::nominal();
    let p = stacking();
    for rate in [20.0, 100.0] {
        let trace = Trace::sample(&p, &arm, rate);
        let keyframe_points: Vec<_> = p
            .keyframes
            .iter()
            .map(|k| {
                let q = arm.angles_from_ticks(&[
                    k.ticks[0], k.ticks[1], k.ticks[2], k.ticks[3], k.ticks[4],
                ]);
                arm.tool_point_and_approach(&q).0
            })
            .collect();
        for (chart, view) in [
            (side_view_chart(&trace, &p, "stacking"), PathView::Side),
            (top_view_chart(&trace, &p, "stacking"), PathView::Top),
        ] {
            assert_eq!(chart.series.len(), 2, "{}", chart.title);
            assert!(chart.equal_aspect);
            let path: Vec<(f64, f64)> = trace
                .samples
                .iter()
                .map(|s| view.project(&s.base_p_tool))
                .collect();
            assert_eq!(chart.series[0].points, path, "{}: the path", chart.title);
            assert_eq!(chart.series[0].style, SeriesStyle::Line);
            let marks = &chart.series[1].points;
            assert_eq!(marks.len(), p.keyframes.len(), "{}", chart.title);
            for (i, (m, k)) in marks.iter().zip(&keyframe_points).enumerate() {
                let k = view.project(k);
                assert!(
                    (m.0 - k.0).abs() <= 1e-12 && (m.1 - k.1).abs() <= 1e-12,
                    "{}: keyframe {i} marker {m:?} vs FK {k:?}",
                    chart.title
                );
            }
            assert_eq!(chart.series[1].style, SeriesStyle::Points);
        }
    }
    let side = side_view_chart(&Trace::sample(&p, &arm, 10.0), &p, "t");
    // The side view plots the distance from the yaw axis, as its caption says.
    assert_eq!(
        (side.x_label.as_str(), side.y_label.as_str()),
        ("r: from the yaw axis [m]", "z [m]")
    );
    let caption = report::captions::caption(Path::new("path-side.png"));
    assert!(
        caption.contains("distance from the yaw axis against height"),
        "{caption}"
    );
    let p0 = p.keyframes[0].ticks;
    let q = arm.angles_from_ticks(&[p0[0], p0[1], p0[2], p0[3], p0[4]]);
    let tool = arm.tool_point_and_approach(&q).0;
    assert_eq!(
        PathView::Side.project(&tool),
        (tool.x.hypot(tool.y), tool.z)
    );
    let top = top_view_chart(&Trace::sample(&p, &arm, 10.0), &p, "t");
    assert_eq!(
        (top.x_label.as_str(), top.y_label.as_str()),
        ("x [m]", "y [m]")
    );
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

#[test]
fn render_writes_a_png_and_an_svg_of_the_requested_size() {
    let arm = Arm::nominal();
    let p = stacking();
    let dir = scratch("sizes");
    let trace = Trace::sample(&p, &arm, 50.0);
    for (i, (chart, size)) in [
        (inputs_chart(&p, "stacking"), (1000, 600)),
        (side_view_chart(&trace, &p, "stacking"), (640, 480)),
        (top_view_chart(&trace, &p, "stacking"), (801, 333)),
    ]
    .into_iter()
    .enumerate()
    {
        let stem = dir.join(format!("chart{i}"));
        let [png, svg] = render(&chart, &stem, size).unwrap();
        assert_eq!(png, dir.join(format!("chart{i}.png")));
        assert_eq!(svg, dir.join(format!("chart{i}.svg")));
        assert_eq!(png_size(&std::fs::read(&png).unwrap()), size);
        let text = String::from_utf8(std::fs::read(&svg).unwrap()).unwrap();
        assert_eq!(svg_size(&text), size);
        assert!(text.contains(&chart.title), "the SVG holds the title");
    }
}

#[test]
fn rendering_is_deterministic() {
    let p = stacking();
    let chart = inputs_chart(&p, "stacking");
    let dir = scratch("deterministic");
    let [a_png, a_svg] = render(&chart, &dir.join("a"), (700, 400)).unwrap();
    let [b_png, b_svg] = render(&chart, &dir.join("b"), (700, 400)).unwrap();
    assert_eq!(std::fs::read(a_png).unwrap(), std::fs::read(b_png).unwrap());
    assert_eq!(std::fs::read(a_svg).unwrap(), std::fs::read(b_svg).unwrap());
    // And over an existing file.
    let [c_png, _] = render(&chart, &dir.join("a"), (700, 400)).unwrap();
    assert_eq!(
        std::fs::read(c_png).unwrap(),
        std::fs::read(dir.join("b.png")).unwrap()
    );
}

fn chart(series: Vec<Vec<(f64, f64)>>, equal_aspect: bool) -> Chart {
    Chart {
        title: "degenerate".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        series: series
            .into_iter()
            .enumerate()
            .map(|(i, points)| Series {
                name: format!("s{i}"),
                points,
                style: if i % 2 == 0 {
                    SeriesStyle::Line
                } else {
                    SeriesStyle::Points
                },
                color: i,
            })
            .collect(),
        y_range: None,
        equal_aspect,
        ..Default::default()
    }
}

#[test]
fn degenerate_charts_render() {
    let dir = scratch("degenerate");
    let cases = [
        ("no-series", vec![]),
        ("empty-series", vec![vec![], vec![]]),
        ("one-point", vec![vec![(1.0, 2.0)]]),
        ("one-point-each", vec![vec![(1.0, 2.0)], vec![(1.0, 2.0)]]),
        ("flat", vec![vec![(0.0, 5.0), (1.0, 5.0), (2.0, 5.0)]]),
        ("vertical", vec![vec![(3.0, 0.0), (3.0, 1.0)]]),
        ("tiny-range", vec![vec![(0.0, 0.0), (1e-12, 1e-12)]]),
        (
            "many-series",
            (0..12)
                .map(|i| vec![(0.0, f64::from(i)), (1.0, -f64::from(i))])
                .collect(),
        ),
    ];
    for (name, series) in cases {
        for equal in [false, true] {
            let c = chart(series.clone(), equal);
            let stem = dir.join(format!("{name}-{equal}"));
            let [png, svg] =
                render(&c, &stem, (400, 300)).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(
                png_size(&std::fs::read(&png).unwrap()),
                (400, 300),
                "{name}"
            );
            assert_eq!(
                svg_size(&std::fs::read_to_string(&svg).unwrap()),
                (400, 300),
                "{name}"
            );
        }
    }
}

#[test]
fn non_finite_points_do_not_break_rendering() {
    // `Chart::bounds` skips them; drawing must not fail or panic either.
    let dir = scratch("non-finite");
    let c = chart(
        vec![vec![
            (0.0, 0.0),
            (f64::NAN, 1.0),
            (1.0, f64::INFINITY),
            (2.0, 2.0),
        ]],
        false,
    );
    assert_eq!(c.bounds(), ((-0.08, 2.08), (-0.08, 2.08)));
    let r = std::panic::catch_unwind(|| render(&c, &dir.join("nan"), (300, 200)));
    let [png, _] = r.expect("no panic").unwrap();
    assert_eq!(png_size(&std::fs::read(png).unwrap()), (300, 200));
}

#[test]
fn bounds_hold_every_point_with_padding() {
    let c = chart(
        vec![vec![(0.0, 10.0), (2.0, 20.0)], vec![(-1.0, 15.0)]],
        false,
    );
    let ((x0, x1), (y0, y1)) = c.bounds();
    assert!((x0 - (-1.0 - 0.12)).abs() < 1e-12 && (x1 - (2.0 + 0.12)).abs() < 1e-12);
    assert!((y0 - 9.6).abs() < 1e-12 && (y1 - 20.4).abs() < 1e-12);
    // Flat data is widened; no data gives the unit box; a fixed y range is kept.
    assert_eq!(
        chart(vec![vec![(1.0, 2.0)]], false).bounds(),
        ((0.5, 1.5), (1.5, 2.5))
    );
    assert_eq!(chart(vec![], false).bounds(), ((0.0, 1.0), (0.0, 1.0)));
    let mut fixed = chart(vec![vec![(0.0, 10.0), (1.0, 20.0)]], false);
    fixed.y_range = Some((0.0, 255.0));
    assert_eq!(fixed.bounds().1, (0.0, 255.0));
}

#[test]
fn an_unwritable_path_is_an_io_error() {
    let dir = scratch("io");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let c = chart(vec![vec![(0.0, 0.0), (1.0, 1.0)]], false);
    // The parent cannot be created: a regular file is in the way.
    let under = file.join("sub/chart");
    match render(&c, &under, (200, 100)) {
        Err(ReportError::Io { file: f, .. }) => {
            assert!(f.contains("a-file"), "{f}");
        }
        other => panic!("expected Io, got {other:?}"),
    }
    for r in [
        render_png(&c, &file.join("x.png"), (200, 100)),
        render_svg(&c, &file.join("x.svg"), (200, 100)),
    ] {
        assert!(matches!(r, Err(ReportError::Io { .. })), "{r:?}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory");
    // Missing parents are created.
    let deep = dir.join("new/deeper/chart");
    let [png, svg] = render(&c, &deep, (200, 100)).unwrap();
    assert!(png.is_file() && svg.is_file());
}

/// The PNG's pixels as RGB, with its width and height.
fn decode_png(path: &Path) -> (Vec<[u8; 3]>, usize, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let (w, h) = (info.width as usize, info.height as usize);
    let pixels = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (pixels, w, h)
}

/// The 8-connected components of the pixels that match `color` (within a small distance,
/// for the stroke's core); their sizes, largest first.
fn components(pixels: &[[u8; 3]], w: usize, h: usize, color: [u8; 3]) -> Vec<usize> {
    let near = |p: &[u8; 3]| {
        p.iter()
            .zip(color)
            .map(|(a, b)| i32::from(*a).abs_diff(i32::from(b)))
            .sum::<u32>()
            <= 40
    };
    let mut seen = vec![false; pixels.len()];
    let mut sizes = Vec::new();
    for start in 0..pixels.len() {
        if seen[start] || !near(&pixels[start]) {
            continue;
        }
        seen[start] = true;
        let mut stack = vec![start];
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if !seen[j] && near(&pixels[j]) {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(size);
    }
    sizes.sort_unstable_by(|a, b| b.cmp(a));
    sizes
}

/// plotters' bitmap backend drew thick polylines as dashes (a path's PNG broke where the
/// SVG was whole): a drawn line must be one connected stroke in the PNG.
#[test]
fn a_thick_line_is_one_connected_stroke_in_the_png() {
    let dir = scratch("stroke");
    // A path like a tool path: a spiral with steps of every direction, and a long
    // program's worth of samples (the thinning is on).
    let spiral: Vec<(f64, f64)> = (0..20_000)
        .map(|i| {
            let t = f64::from(i) * 6e-4;
            (0.05 * t * (3.0 * t).cos(), 0.05 * t * (3.0 * t).sin())
        })
        .collect();
    let zigzag: Vec<(f64, f64)> = (0..200)
        .map(|i| (f64::from(i) * 1e-3, if i % 2 == 0 { 0.0 } else { 0.02 }))
        .collect();
    for (name, points, equal_aspect) in [("spiral", spiral, true), ("zigzag", zigzag, false)] {
        let c = Chart {
            title: format!("{name}: one stroke"),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series: vec![Series {
                name: "path".into(),
                points,
                style: SeriesStyle::Line,
                color: 0,
            }],
            equal_aspect,
            ..Chart::default()
        };
        let [png, _] = render(&c, &dir.join(name), (800, 600)).unwrap();
        let (pixels, w, h) = decode_png(&png);
        // The first palette colour, (31, 119, 180); nothing else in the chart has it.
        let sizes = components(&pixels, w, h, [31, 119, 180]);
        assert!(!sizes.is_empty(), "{name}: the line is not drawn");
        assert!(sizes[0] > 500, "{name}: {sizes:?}");
        assert_eq!(
            sizes.len(),
            1,
            "{name}: the stroke is broken into {} pieces (sizes {:?})",
            sizes.len(),
            &sizes[..sizes.len().min(10)]
        );
    }
}

#[test]
fn every_series_is_in_the_legend_drawn_as_the_series_is_and_beside_the_plot() {
    let dir = scratch("legend");
    let styles = [
        SeriesStyle::Line,
        SeriesStyle::Points,
        SeriesStyle::Hollow,
        SeriesStyle::Cross,
        SeriesStyle::Dashed,
    ];
    let c = Chart {
        title: "legend".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        series: styles
            .iter()
            .enumerate()
            .map(|(i, s)| Series {
                name: format!("series {i} ({s:?})"),
                points: vec![(0.0, i as f64), (1.0, i as f64 + 0.5)],
                style: *s,
                color: i,
            })
            .collect(),
        ..Chart::default()
    };
    let [png, svg] = render(&c, &dir.join("legend"), (900, 500)).unwrap();
    let text = std::fs::read_to_string(svg).unwrap();
    for s in &c.series {
        assert!(text.contains(&s.name), "{} is not in the legend", s.name);
    }
    // Every colour appears right of the plot (the legend column), none of it over data.
    // The plot ends where the x axis (the row with the longest black run) ends.
    let (pixels, w, h) = decode_png(&png);
    let black = |x: usize, y: usize| pixels[y * w + x].iter().all(|c| *c < 60);
    let axis_row = (0..h)
        .max_by_key(|&y| (0..w).filter(|&x| black(x, y)).count())
        .unwrap();
    let frame_right = (0..w).rev().find(|&x| black(x, axis_row)).unwrap();
    assert!(
        frame_right < w * 9 / 10,
        "the plot ends at x = {frame_right} of {w}"
    );
    for (i, rgb) in [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
    ]
    .iter()
    .enumerate()
    {
        let right = (0..h)
            .flat_map(|y| (frame_right + 2..w).map(move |x| (x, y)))
            .filter(|&(x, y)| pixels[y * w + x] == *rgb)
            .count();
        assert!(right >= 4, "series {i}: {right} legend pixels of {rgb:?}");
    }
}

#[test]
fn a_simulation_charts_the_inputs_and_the_tool_path_from_the_side_and_from_above() {
    let p = stacking();
    let trace = Trace::sample(&p, &Arm::nominal(), 20.0);
    let charts = report::simulation_charts(&p, &trace, "stacking");
    let stems: Vec<&str> = charts.iter().map(|(s, _)| *s).collect();
    assert_eq!(stems, ["inputs", "path-side", "path-top"]);
    assert_eq!(charts[0].1, inputs_chart(&p, "stacking"));
    assert_eq!(charts[1].1, side_view_chart(&trace, &p, "stacking"));
    assert_eq!(charts[2].1, top_view_chart(&trace, &p, "stacking"));
}
