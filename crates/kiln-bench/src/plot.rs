//! `kiln bench --plot DIR`: the bench's results as charts, drawn with `plotters` from the
//! same JSON that `--json` writes, so a saved run can be drawn again (`--from-json FILE`).
//!
//! - `bake-error-vs-time.png`: RMS error against seconds, log-log, for Cycles' bakes at each
//!   sample count and for kiln's settings, all against the one Cycles reference (without Blender,
//!   kiln's settings against its own converged bake, and the title says so);
//! - `frame-SUITE.png` (render, shadows, prebaked): each configuration's frame time, split into its
//!   passes (medians of glFinish-bracketed passes), the default configuration marked;
//! - `scale.png`: the scale suite's ray rate and peak memory against triangles;
//! - `frame-web.png`: the web suite's two pages, each one's median frame as a bar and each run's
//!   median as a mark, with their ratio.

use anyhow::Context;
use plotters::prelude::*;
use serde_json::Value;
use std::path::PathBuf;

const WIDTH: u32 = 960;
const HEIGHT: u32 = 540;
/// The family the charts name; bound to a TrueType file found on the system (`font_bytes`).
const FONT: &str = "sans-serif";

/// One chart: its file name and its pixels.
pub struct Chart {
    /// The file name it is written under (`frame-shadows.png`).
    pub name: String,
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// RGBA8, row 0 at the top.
    pub rgba: Vec<u8>,
}

/// Draws every chart the results hold data for, in the order `kiln bench --plot` writes them.
pub fn charts(results: &serde_json::Map<String, Value>) -> anyhow::Result<Vec<Chart>> {
    register_font()?;
    let mut charts = Vec::new();
    let mut emit = |name: &str, rgb: Vec<u8>| {
        let rgba: Vec<u8> = rgb.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        charts.push(Chart { name: name.to_string(), width: WIDTH, height: HEIGHT, rgba });
    };
    if let Some(bake) = results.get("bake") {
        emit("bake-error-vs-time.png", bake_chart(bake)?);
    }
    for suite in ["frames", "shadows", "prebaked", "surfaces"] {
        let rows = match suite {
            // The render suite's rows are the top-level array; the others nest them.
            "frames" => results.get(suite),
            _ => results.get(suite).and_then(|s| s.get("frames")),
        };
        if let Some(rows) = rows.and_then(Value::as_array).filter(|r| r.iter().any(|r| r.get("passes_ms").is_some())) {
            let name = if suite == "frames" { "render" } else { suite };
            emit(&format!("frame-{name}.png"), frame_chart(name, rows)?);
        }
    }
    if let Some(rows) = results.get("scale").and_then(Value::as_array) {
        emit("scale.png", scale_chart(rows)?);
    }
    if let Some(web) = results.get("web") {
        emit("frame-web.png", web_chart(web)?);
    }
    Ok(charts)
}

/// TrueType fonts are read from the system (DejaVu Sans, Debian's `fonts-dejavu-core`, or any
/// file `KILN_FONT` names) rather than compiled in: the charts are a developer's view.
fn font_bytes() -> anyhow::Result<Vec<u8>> {
    let mut candidates: Vec<PathBuf> = std::env::var_os("KILN_FONT").map(PathBuf::from).into_iter().collect();
    candidates.extend(
        [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
            "/Library/Fonts/Arial.ttf",
            "C:\\Windows\\Fonts\\arial.ttf",
        ]
        .map(PathBuf::from),
    );
    candidates.iter().find_map(|p| std::fs::read(p).ok()).with_context(|| {
        "bench --plot: no TrueType font for the charts' text; install DejaVu Sans (Debian: apt-get install fonts-dejavu-core) or set KILN_FONT to a .ttf file"
    })
}

fn register_font() -> anyhow::Result<()> {
    static REGISTERED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let bytes: &'static [u8] = Box::leak(font_bytes().map_err(|e| e.to_string())?.into_boxed_slice());
            plotters::style::register_font(FONT, FontStyle::Normal, bytes)
                .map_err(|_| "bench --plot: the font file is not a TrueType font KILN_FONT can use".to_string())
        })
        .clone()
        .map_err(anyhow::Error::msg)
}

/// A drawing error from plotters as one line.
fn drawn<T, E: std::fmt::Debug>(r: Result<T, E>) -> anyhow::Result<T> {
    r.map_err(|e| anyhow::anyhow!("bench --plot: drawing failed: {e:?}"))
}

/// Series colours in a fixed order, readable on white.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
/// Cycles' colour in the bake chart, kiln's settings take the palette from its start.
const CYCLES_COLOUR: RGBColor = RGBColor(214, 39, 40);
const KILN_COLOUR: RGBColor = RGBColor(31, 119, 180);

fn f(v: &Value, key: &str) -> Option<f64> {
    v.get(key).and_then(Value::as_f64).filter(|x| x.is_finite())
}

/// A log axis range around the values, from just under the power of ten below them to 1.5
/// times the largest: plotters ticks a log axis from the first power of ten inside its range.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.filter(|v| *v > 0.0).fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return 0.1..10.0;
    }
    10f64.powf(lo.log10().floor()) * 0.99..hi * 1.5
}

/// The labelled series' legend in a framed box, the same in every chart.
fn series_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> anyhow::Result<()> {
    drawn(
        chart
            .configure_series_labels()
            .position(position)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw(),
    )
}

/// A tick label without trailing zeros: 0.5, 2, 10.
fn tidy(v: f64) -> String {
    let s = format!("{v:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn bake_chart(bake: &Value) -> anyhow::Result<Vec<u8>> {
    // (seconds, error) of Cycles' bakes, and (label, seconds, error) of kiln's, against one reference.
    let live = bake.get("cycles").filter(|c| c.get("skipped").is_none());
    type Setting = (String, f64, f64);
    let (cycles, kiln, title): (Vec<(f64, f64)>, Vec<Setting>, String) = match live {
        Some(c) => (
            c["cycles"].as_array().into_iter().flatten().filter_map(|r| Some((f(r, "seconds")?, f(r, "rms_error")?))).collect(),
            c["kiln"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|r| Some((r["kiln"].as_str()?.to_string(), f(r, "seconds")?, f(r, "rms_error_vs_cycles")?)))
                .collect(),
            match f(c, "reference_noise") {
                Some(noise) => format!(
                    "bake error against Cycles at {} x {} samples ({:.0} s), less its noise ({:.2}%)",
                    c["reference_bakes"],
                    c["reference_samples"],
                    f(c, "reference_seconds").unwrap_or(0.0),
                    noise * 100.0
                ),
                None => format!(
                    "bake error against Cycles at {} samples ({:.0} s), calibration scene",
                    c["reference_samples"],
                    f(c, "reference_seconds").unwrap_or(0.0)
                ),
            },
        ),
        None => (
            Vec::new(),
            bake["runs"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|r| {
                    let label = match r["quality"].as_str() {
                        Some(q) => format!("--quality {q}"),
                        None => format!("{} rays, filter {}", r["samples"], r["filter_levels"]),
                    };
                    Some((label, f(r, "seconds")?, f(r, "rms_error")?))
                })
                .collect(),
            "bake error against kiln's converged bake (Blender not found: no Cycles curve)".to_string(),
        ),
    };
    let xs = log_range(cycles.iter().map(|p| p.0).chain(kiln.iter().map(|p| p.1)));
    let ys = log_range(cycles.iter().map(|p| p.1).chain(kiln.iter().map(|p| p.2)).map(|e| e * 100.0));
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        drawn(root.fill(&WHITE))?;
        let mut chart = drawn(
            ChartBuilder::on(&root)
                .caption(title, (FONT, 20))
                .margin(16)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d(xs.log_scale(), ys.log_scale()),
        )?;
        drawn(
            chart
                .configure_mesh()
                .x_desc("seconds (log)")
                .y_desc("RMS error, % (log)")
                .x_labels(30)
                .y_labels(16)
                .x_label_formatter(&|v| tidy(*v))
                .y_label_formatter(&|v| tidy(*v))
                .label_style((FONT, 14))
                .draw(),
        )?;
        if !cycles.is_empty() {
            let line: Vec<(f64, f64)> = cycles.iter().map(|&(s, e)| (s, e * 100.0)).collect();
            drawn(chart.draw_series(LineSeries::new(line.clone(), CYCLES_COLOUR.stroke_width(2))))?
                .label("Cycles, 16 to 256 samples")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], CYCLES_COLOUR.stroke_width(2)));
            drawn(chart.draw_series(line.iter().map(|&p| Circle::new(p, 4, CYCLES_COLOUR.filled()))))?;
        }
        // Cycles owns red in this chart; kiln's settings take the other colours in turn.
        let kiln_colours: Vec<RGBColor> = PALETTE.iter().copied().filter(|c| *c != CYCLES_COLOUR).collect();
        for (i, (label, s, e)) in kiln.iter().enumerate() {
            let colour = kiln_colours[i % kiln_colours.len()];
            drawn(chart.draw_series(std::iter::once(TriangleMarker::new((*s, e * 100.0), 7, colour.filled()))))?
                .label(format!("kiln, {label}"))
                .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, colour.filled()));
        }
        series_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        drawn(root.present())?;
    }
    Ok(buf)
}

fn frame_chart(suite: &str, rows: &[Value]) -> anyhow::Result<Vec<u8>> {
    // Each pass label keeps one colour across the rows, in order of first appearance.
    let mut labels: Vec<String> = Vec::new();
    // (name, whole frame ms, (pass label index, ms) in order)
    type Bar = (String, f64, Vec<(usize, f64)>);
    let bars: Vec<Bar> = rows
        .iter()
        .map(|r| {
            let name = r["config"].as_str().or_else(|| r["view"].as_str()).unwrap_or("?");
            let name = if r["default"] == true { format!("{name} (default)") } else { name.to_string() };
            let passes = r["passes_ms"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|p| {
                    let label = p["pass"].as_str()?.to_string();
                    let i = labels.iter().position(|l| *l == label).unwrap_or_else(|| {
                        labels.push(label);
                        labels.len() - 1
                    });
                    Some((i, f(p, "ms")?))
                })
                .collect();
            (name, f(r, "ms_per_frame").unwrap_or(0.0), passes)
        })
        .collect();
    let max_ms = bars.iter().map(|b| b.1.max(b.2.iter().map(|p| p.1).sum())).fold(1.0, f64::max) * 1.05;
    let n = bars.len();
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        drawn(root.fill(&WHITE))?;
        let (plot_area, legend_area) = root.split_horizontally(WIDTH - 190);
        let mut chart = drawn(
            ChartBuilder::on(&plot_area)
                .caption(format!("{suite}: ms per frame, by pass (glFinish brackets)"), (FONT, 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(360)
                .build_cartesian_2d(0.0..max_ms, 0.0..n as f64),
        )?;
        let name_of = |y: &f64| -> String {
            let i = n.saturating_sub(1 + y.floor() as usize);
            let name = bars.get(i).map(|b| b.0.as_str()).unwrap_or("");
            if name.chars().count() > 52 {
                format!("{}…", name.chars().take(51).collect::<String>())
            } else {
                name.to_string()
            }
        };
        drawn(
            chart
                .configure_mesh()
                .disable_y_mesh()
                .y_labels(n * 2 + 1)
                .y_label_formatter(&|y| if (y.fract() - 0.5).abs() < 0.01 { name_of(y) } else { String::new() })
                .x_desc("ms")
                .label_style((FONT, 13))
                .draw(),
        )?;
        for (row, (_, total, passes)) in bars.iter().enumerate() {
            let (y0, y1) = ((n - 1 - row) as f64 + 0.15, (n - 1 - row) as f64 + 0.85);
            let mut x = 0.0;
            for &(label, ms) in passes {
                let colour = PALETTE[label % PALETTE.len()];
                drawn(chart.draw_series(std::iter::once(Rectangle::new([(x, y0), (x + ms, y1)], colour.filled()))))?;
                x += ms;
            }
            // The whole frame (read back included) as an outline: what the passes do not hold.
            drawn(chart.draw_series(std::iter::once(Rectangle::new([(0.0, y0), (*total, y1)], BLACK.stroke_width(1)))))?;
        }
        // The legend: one swatch per pass label.
        for (i, label) in labels.iter().enumerate() {
            let y = 60 + i as i32 * 22;
            drawn(legend_area.draw(&Rectangle::new([(8, y), (24, y + 14)], PALETTE[i % PALETTE.len()].filled())))?;
            drawn(legend_area.draw(&Text::new(label.clone(), (30, y), (FONT, 13).into_font().color(&BLACK))))?;
        }
        let y = 60 + labels.len() as i32 * 22;
        drawn(legend_area.draw(&Rectangle::new([(8, y), (24, y + 14)], BLACK.stroke_width(1))))?;
        drawn(legend_area.draw(&Text::new("whole frame, unbracketed", (30, y), (FONT, 13).into_font().color(&BLACK))))?;
        drawn(root.present())?;
    }
    Ok(buf)
}

fn scale_chart(rows: &[Value]) -> anyhow::Result<Vec<u8>> {
    let points: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((f(r, "triangles")?, f(r, "mrays_per_s")?, f(r, "peak_rss_bytes").unwrap_or(0.0) / 1048576.0)))
        .collect();
    let xs = log_range(points.iter().map(|p| p.0));
    let rate_max = points.iter().map(|p| p.1).fold(1.0, f64::max) * 1.2;
    let mem_max = points.iter().map(|p| p.2).fold(1.0, f64::max) * 1.2;
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        drawn(root.fill(&WHITE))?;
        let mut chart = drawn(
            ChartBuilder::on(&root)
                .caption("bake at scale: ray rate and peak memory against triangles", (FONT, 20))
                .margin(16)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .right_y_label_area_size(64)
                .build_cartesian_2d(xs.clone().log_scale(), 0.0..rate_max),
        )?
        .set_secondary_coord(xs.log_scale(), 0.0..mem_max);
        drawn(
            chart
                .configure_mesh()
                .x_desc("triangles (log)")
                .y_desc("M rays/s")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .label_style((FONT, 14))
                .draw(),
        )?;
        drawn(chart.configure_secondary_axes().y_desc("peak memory, MB").label_style((FONT, 14)).draw())?;
        let rate: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
        let mem: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.2)).collect();
        drawn(chart.draw_series(LineSeries::new(rate.clone(), KILN_COLOUR.stroke_width(2))))?
            .label("M rays/s")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], KILN_COLOUR.stroke_width(2)));
        drawn(chart.draw_series(rate.iter().map(|&p| Circle::new(p, 4, KILN_COLOUR.filled()))))?;
        let orange = PALETTE[1];
        drawn(chart.draw_secondary_series(LineSeries::new(mem.clone(), orange.stroke_width(2))))?
            .label("peak memory, MB")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], orange.stroke_width(2)));
        drawn(chart.draw_secondary_series(mem.iter().map(|&p| Circle::new(p, 4, orange.filled()))))?;
        series_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        drawn(root.present())?;
    }
    Ok(buf)
}

/// The web suite: kiln's page and three.js's, the median of every timed frame as a bar, each
/// run's median as a black mark on it.
fn web_chart(web: &Value) -> anyhow::Result<Vec<u8>> {
    let pages = [("kiln", "kiln web (WebGL1): lightmaps, stencil volumes"), ("three", "three.js 0.187 + kiln-three: PCF shadow maps")];
    let median = |p: &str| f(web, &format!("{p}_ms")).unwrap_or(0.0);
    let runs = |p: &str| -> Vec<f64> {
        web["runs"].as_array().into_iter().flatten().filter(|r| r["page"] == p).filter_map(|r| f(r, "median_ms")).collect()
    };
    let max_ms = pages.iter().flat_map(|(p, _)| runs(p).into_iter().chain([median(p)])).fold(1.0, f64::max) * 1.1;
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        drawn(root.fill(&WHITE))?;
        let caption = format!(
            "web, 640x480, headless Chromium: ms per frame (gl.finish + one-pixel read brackets); kiln / three.js = {:.2}",
            f(web, "ratio").unwrap_or(f64::NAN)
        );
        let mut chart = drawn(
            ChartBuilder::on(&root)
                .caption(caption, (FONT, 18))
                .margin(16)
                .x_label_area_size(40)
                .y_label_area_size(330)
                .build_cartesian_2d(0.0..max_ms, 0.0..2.0),
        )?;
        let label = |y: &f64| -> String {
            let i = 1usize.saturating_sub(y.floor() as usize);
            if (y.fract() - 0.5).abs() < 0.01 {
                pages.get(i).map_or(String::new(), |p| p.1.to_string())
            } else {
                String::new()
            }
        };
        drawn(
            chart
                .configure_mesh()
                .disable_y_mesh()
                .y_labels(5)
                .y_label_formatter(&label)
                .x_desc("ms per frame, median")
                .label_style((FONT, 13))
                .draw(),
        )?;
        for (row, (page, _)) in pages.iter().enumerate() {
            let (y0, y1) = ((1 - row) as f64 + 0.2, (1 - row) as f64 + 0.8);
            drawn(chart.draw_series(std::iter::once(Rectangle::new([(0.0, y0), (median(page), y1)], PALETTE[row].filled()))))?;
            let marks = runs(page).into_iter().map(|ms| PathElement::new(vec![(ms, y0 - 0.05), (ms, y1 + 0.05)], BLACK.stroke_width(2)));
            drawn(chart.draw_series(marks))?;
        }
        drawn(root.present())?;
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A font to draw with; without one the tests skip, except under CI (`.ci/run` installs
    /// fonts-dejavu-core), where they fail.
    fn have_font() -> bool {
        match register_font() {
            Ok(()) => true,
            Err(e) if std::env::var_os("CI").is_none() => {
                eprintln!("skipped: {e}");
                false
            }
            Err(e) => panic!("{e}"),
        }
    }

    fn count(rgb: &[u8], c: RGBColor) -> usize {
        rgb.chunks_exact(3).filter(|p| p[0] == c.0 && p[1] == c.1 && p[2] == c.2).count()
    }

    #[test]
    fn the_bake_chart_draws_the_cycles_curve_and_each_kiln_setting() {
        if !have_font() {
            return;
        }
        let bake = serde_json::json!({"cycles": {"reference_samples": 1024, "reference_seconds": 80.0,
            "cycles": [{"samples": 16, "seconds": 1.0, "rms_error": 0.04}, {"samples": 256, "seconds": 15.0, "rms_error": 0.008}],
            "kiln": [{"kiln": "default", "seconds": 2.0, "rms_error_vs_cycles": 0.005}]}});
        let rgb = bake_chart(&bake).unwrap();
        assert!(count(&rgb, CYCLES_COLOUR) > 200, "the Cycles curve");
        assert!(count(&rgb, PALETTE[0]) > 40, "kiln's marker");
        // Without Cycles the kiln points still draw, against kiln's own reference.
        let alone = serde_json::json!({"cycles": {"skipped": "no blender"}, "runs": [{"samples": 16, "filter_levels": 2, "seconds": 0.5, "rms_error": 0.007}]});
        let rgb = bake_chart(&alone).unwrap();
        assert_eq!(count(&rgb, CYCLES_COLOUR), 0);
        assert!(count(&rgb, PALETTE[0]) > 40);
    }

    #[test]
    fn the_frame_chart_splits_each_bar_by_pass_in_proportion() {
        if !have_font() {
            return;
        }
        // Two frames: the second's volumes take three times the first's base pass.
        let rows: Vec<Value> = serde_json::from_value(serde_json::json!([
            {"config": "off", "ms_per_frame": 10.0, "passes_ms": [{"pass": "base", "ms": 10.0}]},
            {"config": "on", "default": true, "ms_per_frame": 40.0, "passes_ms": [{"pass": "base", "ms": 10.0}, {"pass": "volumes light 0", "ms": 30.0}]}
        ]))
        .unwrap();
        let rgb = frame_chart("shadows", &rows).unwrap();
        let (base, volumes) = (count(&rgb, PALETTE[0]), count(&rgb, PALETTE[1]));
        // Two base segments, one volume segment three times as long (plus the legend swatches).
        let ratio = volumes as f64 / base as f64;
        assert!((1.3..1.7).contains(&ratio), "volumes {volumes} px against base {base} px");
    }
}
