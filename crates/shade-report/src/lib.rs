//! Error against run time: the measurements behind `shadec report`.
//!
//! Image metrics against a reference ([`rmse`], [`relmse`] in linear
//! radiance, [`flip`] on 8-bit sRGB through NVIDIA's FLIP), timing summaries
//! ([`Timing`]), the Pareto front of error against time ([`pareto`]) and the
//! writers of `report.csv`, `report.md` and `report.svg`. Rendering is the
//! caller's business: this crate sees pixels and seconds only.

use std::fmt::Write as _;

/// Root-mean-square difference over every channel of every pixel.
pub fn rmse(test: &[[f32; 3]], reference: &[[f32; 3]]) -> f64 {
    assert_eq!(test.len(), reference.len(), "images differ in size");
    if test.is_empty() {
        return 0.0;
    }
    let sum: f64 =
        test.iter().zip(reference).flat_map(|(a, b)| (0..3).map(move |c| (a[c] as f64 - b[c] as f64).powi(2))).sum();
    (sum / (3 * test.len()) as f64).sqrt()
}

/// Relative mean square error: the mean over channels and pixels of
/// `(v - ref)^2 / (ref + 0.01)^2` (the 0.01 keeps black pixels from
/// dominating).
pub fn relmse(test: &[[f32; 3]], reference: &[[f32; 3]]) -> f64 {
    assert_eq!(test.len(), reference.len(), "images differ in size");
    if test.is_empty() {
        return 0.0;
    }
    let sum: f64 = test
        .iter()
        .zip(reference)
        .flat_map(|(a, b)| {
            (0..3).map(move |c| {
                let (v, r) = (a[c] as f64, b[c] as f64);
                (v - r).powi(2) / (r + 0.01).powi(2)
            })
        })
        .sum();
    sum / (3 * test.len()) as f64
}

/// Mean LDR FLIP error (0: identical, 1: as different as can be) of two
/// 8-bit sRGB images (`width * height * 3` bytes each, rows from the top),
/// at FLIP's default viewing condition (67 pixels per degree: a 0.7 m wide
/// 4K monitor seen from 0.7 m).
pub fn flip(test_srgb8: &[u8], reference_srgb8: &[u8], width: u32, height: u32) -> f64 {
    let n = width as usize * height as usize * 3;
    assert!(test_srgb8.len() == n && reference_srgb8.len() == n, "images differ in size");
    if n == 0 {
        return 0.0;
    }
    let r = nv_flip::FlipImageRgb8::with_data(width, height, reference_srgb8);
    let t = nv_flip::FlipImageRgb8::with_data(width, height, test_srgb8);
    let map = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&map).mean() as f64
}

/// Median, minimum and maximum of repeated timings (seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Timing {
    /// Summarises `seconds` (at least one value).
    pub fn of(seconds: &[f64]) -> Timing {
        assert!(!seconds.is_empty(), "no timings");
        let mut s = seconds.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
        Timing { median, min: s[0], max: s[n - 1] }
    }
}

/// One strategy at one setting, measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The strategy (one curve of the plot).
    pub strategy: String,
    /// Samples per pixel actually taken.
    pub spp: u32,
    /// `f32` or `f64`.
    pub precision: String,
    /// Analytic filtering (ray differentials drive the footprints) on.
    pub filtering: bool,
    /// Surfaces specialized for the scene.
    pub specialization: bool,
    pub time: Timing,
    pub rmse: f64,
    pub relmse: f64,
    pub flip: f64,
}

/// The columns of `report.csv`, in order.
pub const CSV_COLUMNS: [&str; 11] = [
    "strategy",
    "spp",
    "precision",
    "filtering",
    "specialization",
    "median_s",
    "min_s",
    "max_s",
    "rmse",
    "relmse",
    "flip",
];

fn on_off(b: bool) -> &'static str {
    if b { "on" } else { "off" }
}

/// `report.csv`: a header line of [`CSV_COLUMNS`], then one line per row.
pub fn csv(rows: &[Row]) -> String {
    let mut out = CSV_COLUMNS.join(",");
    out.push('\n');
    for r in rows {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6e},{:.6e},{:.6e}",
            r.strategy.replace([',', '\n', '"'], "_"),
            r.spp,
            r.precision,
            on_off(r.filtering),
            on_off(r.specialization),
            r.time.median,
            r.time.min,
            r.time.max,
            r.rmse,
            r.relmse,
            r.flip
        );
    }
    out
}

/// Which error a Pareto front or plot is over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    Rmse,
    RelMse,
    Flip,
}

impl Metric {
    pub fn of(self, r: &Row) -> f64 {
        match self {
            Metric::Rmse => r.rmse,
            Metric::RelMse => r.relmse,
            Metric::Flip => r.flip,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Metric::Rmse => "RMSE",
            Metric::RelMse => "relMSE",
            Metric::Flip => "FLIP",
        }
    }
}

/// The Pareto front of error against median time: the indices of the rows
/// no other row beats on both (faster, or as fast, and with an error not
/// 0.1% above), from the fastest to the most accurate. For an error target `e`, the
/// first row of the front whose error is at most `e` is the cheapest way
/// to reach it.
pub fn pareto(rows: &[Row], metric: Metric) -> Vec<usize> {
    let mut order: Vec<usize> = (0..rows.len()).filter(|&i| metric.of(&rows[i]).is_finite()).collect();
    order.sort_by(|&a, &b| {
        rows[a].time.median.total_cmp(&rows[b].time.median).then(metric.of(&rows[a]).total_cmp(&metric.of(&rows[b])))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in order {
        let e = metric.of(&rows[i]);
        // Better by more than 0.1%: the f32 and f64 images of one setting
        // differ in the eighth digit, which is no reason to list both.
        if e < best * (1.0 - 1e-3) {
            best = e;
            front.push(i);
        }
    }
    front
}

/// What `report.md` says about how the reference was made.
#[derive(Clone, Debug, Default)]
pub struct ReferenceInfo {
    pub spp: u32,
    /// The RMSE between the last two estimates.
    pub last_delta: f64,
    pub tolerance: f64,
    /// Whether the tolerance was met (else the cap stopped it).
    pub converged: bool,
    /// Whether it came from the cache.
    pub cached: bool,
    pub seconds: f64,
}

fn setting(r: &Row) -> String {
    format!(
        "{} spp, {}, filtering {}, specialization {}",
        r.spp,
        r.precision,
        on_off(r.filtering),
        on_off(r.specialization)
    )
}

/// `report.md`: what was measured, the table, and the Pareto fronts for
/// RMSE and FLIP.
pub fn markdown(title: &str, size: (u32, u32), repeats: usize, reference: &ReferenceInfo, rows: &[Row]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Error against run time: {title}\n");
    let _ = writeln!(
        md,
        "{}x{} pixels; each time is the median (min..max) of {repeats} run(s), wall clock, rendering only \
         (the scene is loaded and its shaders checked beforehand).\n",
        size.0, size.1
    );
    let _ = writeln!(
        md,
        "Reference: f64, no analytic filtering (point samples), {} spp, {}: the RMSE between the last two \
         estimates (each with 4 times the samples of the one before) was {:.3e} against a tolerance of {:.1e}{}.\n",
        reference.spp,
        if reference.converged { "converged" } else { "stopped by the sample cap, not converged" },
        reference.last_delta,
        reference.tolerance,
        if reference.cached {
            " (reused from the cache)".to_string()
        } else {
            format!(" ({:.2} s to render)", reference.seconds)
        }
    );
    if reference.last_delta.is_finite() {
        let _ = writeln!(
            md,
            "Errors below about {:.1e} RMSE are within the reference's own noise.\n",
            reference.last_delta / 2.0
        );
    } else {
        md.push_str("The cap allowed a single estimate: the reference's own error is unknown.\n\n");
    }
    md.push_str("| strategy | spp | precision | filtering | specialization | median s | min s | max s | RMSE | relMSE | FLIP |\n");
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.3e} | {:.3e} | {:.4} |",
            r.strategy,
            r.spp,
            r.precision,
            on_off(r.filtering),
            on_off(r.specialization),
            r.time.median,
            r.time.min,
            r.time.max,
            r.rmse,
            r.relmse,
            r.flip
        );
    }
    for metric in [Metric::Rmse, Metric::Flip] {
        let _ = writeln!(md, "\n## Pareto front ({})\n", metric.name());
        let _ = writeln!(
            md,
            "The cheapest way to reach each {} level: for a target, take the first line whose error is at most it.\n",
            metric.name()
        );
        let _ = writeln!(md, "| {} at most | cheapest | setting | median s |", metric.name());
        md.push_str("|---|---|---|---|\n");
        for i in pareto(rows, metric) {
            let r = &rows[i];
            let _ = writeln!(md, "| {:.3e} | {} | {} | {:.4} |", metric.of(r), r.strategy, setting(r), r.time.median);
        }
    }
    md
}

const COLORS: [(u8, u8, u8); 8] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (148, 103, 189),
    (255, 127, 14),
    (23, 190, 207),
    (140, 86, 75),
    (227, 119, 194),
];

/// The strategies in order of first appearance.
pub fn strategies(rows: &[Row]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        if !names.contains(&r.strategy) {
            names.push(r.strategy.clone());
        }
    }
    names
}

/// `report.svg`: RMSE and FLIP against median seconds, log-log, one curve
/// per strategy (its settings in the order of the rows), side by side.
pub fn plot_svg(title: &str, rows: &[Row]) -> Result<String, String> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| format!("cannot draw the plot: {e}");
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(|e| err(&e))?;
        let panels = root.split_evenly((1, 2));
        let names = strategies(rows);
        let floor = 1e-9;
        for (panel, metric) in panels.iter().zip([Metric::Rmse, Metric::Flip]) {
            let xs: Vec<f64> = rows.iter().map(|r| r.time.median.max(floor)).collect();
            let ys: Vec<f64> = rows.iter().map(|r| metric.of(r).max(floor)).collect();
            let range = |v: &[f64]| {
                let lo = v.iter().copied().filter(|x| x.is_finite()).fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().filter(|x| x.is_finite()).fold(0.0, f64::max);
                if !lo.is_finite() || hi <= 0.0 { (1e-3, 1.0) } else { (lo / 1.5, (hi * 1.5).max(lo * 2.0)) }
            };
            let (x0, x1) = range(&xs);
            let (y0, y1) = range(&ys);
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{} against time", metric.name()), ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .light_line_style(RGBColor(240, 240, 240))
                .x_desc("seconds (median of the repeats)")
                .y_desc(metric.name())
                .x_label_formatter(&|x| format!("{x:.2e}"))
                .y_label_formatter(&|y| format!("{y:.1e}"))
                .draw()
                .map_err(|e| err(&e))?;
            for (k, name) in names.iter().enumerate() {
                let (r, g, b) = COLORS[k % COLORS.len()];
                let color = RGBColor(r, g, b);
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .zip(xs.iter().zip(&ys))
                    .filter(|(row, _)| &row.strategy == name)
                    .map(|(_, (x, y))| (*x, *y))
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                    .map_err(|e| err(&e))?
                    .label(name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, color.filled()))).map_err(|e| err(&e))?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

/// FNV-1a, 64 bits: a hash that stays the same across builds and
/// platforms (for cache keys).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(strategy: &str, t: f64, e: f64) -> Row {
        Row {
            strategy: strategy.into(),
            spp: 1,
            precision: "f32".into(),
            filtering: true,
            specialization: true,
            time: Timing { median: t, min: t, max: t },
            rmse: e,
            relmse: e,
            flip: e,
        }
    }

    #[test]
    fn rmse_and_relmse_of_known_images() {
        let a = [[0.0f32, 0.0, 0.0], [1.0, 1.0, 1.0]];
        let b = [[0.0f32, 0.0, 0.0], [0.0, 0.0, 0.0]];
        assert_eq!(rmse(&a, &a), 0.0);
        // Three of six channels differ by 1: sqrt(3/6).
        assert!((rmse(&a, &b) - 0.5f64.sqrt()).abs() < 1e-12);
        // Against b (reference 0): 3 * 1/0.01^2 / 6.
        assert!((relmse(&a, &b) - 5000.0).abs() < 1e-6);
        // Against a: the black pixel is 0 both ways, the white one 1/1.01^2.
        assert!((relmse(&b, &a) - 0.5 / 1.01f64.powi(2)).abs() < 1e-12);
    }

    #[test]
    fn flip_is_zero_for_identical_images_and_grows_with_difference() {
        let (w, h) = (16u32, 12u32);
        let grey: Vec<u8> = vec![128; (w * h * 3) as usize];
        let mut noisy = grey.clone();
        for (i, v) in noisy.iter_mut().enumerate() {
            if (i / 3) % 2 == 0 {
                *v = 200;
            }
        }
        let mut slight = grey.clone();
        for (i, v) in slight.iter_mut().enumerate() {
            if (i / 3) % 2 == 0 {
                *v = 140;
            }
        }
        assert_eq!(flip(&grey, &grey, w, h), 0.0);
        let big = flip(&noisy, &grey, w, h);
        let small = flip(&slight, &grey, w, h);
        assert!(big > small && small > 0.0, "flip: big {big}, small {small}");
        assert!(big <= 1.0);
    }

    #[test]
    fn timing_median_and_spread() {
        assert_eq!(Timing::of(&[3.0, 1.0, 2.0]), Timing { median: 2.0, min: 1.0, max: 3.0 });
        assert_eq!(Timing::of(&[4.0, 1.0]), Timing { median: 2.5, min: 1.0, max: 4.0 });
    }

    #[test]
    fn pareto_keeps_only_undominated_rows() {
        let rows = vec![
            row("a", 1.0, 0.5),
            row("a", 2.0, 0.2),
            row("b", 1.5, 0.6), // slower and worse than the first
            row("b", 3.0, 0.05),
            row("c", 4.0, 0.1), // slower and worse than the fourth
            row("c", 0.5, f64::NAN),
        ];
        assert_eq!(pareto(&rows, Metric::Rmse), vec![0, 1, 3]);
    }

    #[test]
    fn csv_has_the_columns_and_one_line_per_row() {
        let rows = vec![row("supersample", 0.25, 0.125), row("filtered", 0.5, 0.0625)];
        let text = csv(&rows);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], CSV_COLUMNS.join(","));
        let cells: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(cells.len(), CSV_COLUMNS.len());
        assert_eq!(cells[0], "supersample");
        assert_eq!(cells[3], "on");
        assert_eq!(cells[5].parse::<f64>().unwrap(), 0.25);
        assert_eq!(cells[8].parse::<f64>().unwrap(), 0.125);
    }

    #[test]
    fn markdown_names_the_front() {
        let rows = vec![row("supersample", 1.0, 0.5), row("filtered", 0.5, 0.1)];
        let md = markdown("t", (4, 3), 3, &ReferenceInfo::default(), &rows);
        let front = md.split("## Pareto front (RMSE)").nth(1).unwrap();
        let front = front.split("## Pareto").next().unwrap();
        assert!(front.contains("| filtered |"));
        assert!(!front.contains("| supersample |"), "{front}");
    }

    #[test]
    fn svg_plot_is_written() {
        let rows = vec![row("a", 0.1, 0.5), row("a", 0.2, 0.25), row("b", 0.15, 0.1), row("b", 0.3, 0.0)];
        let text = plot_svg("test", &rows).unwrap();
        assert!(text.starts_with("<svg") && text.contains("polyline"), "{}", &text[..text.len().min(200)]);
        assert!(text.contains("\na\n</text>") && text.contains("\nb\n</text>"), "legend");
    }

    #[test]
    fn fnv_is_stable() {
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
    }
}
