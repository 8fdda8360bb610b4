//! The thesis's figures for an experiment (`contourlab experiment ID --plot DIR`): the panels of
//! the figures of its section, variants overlaid, titled with the figure numbers they stand
//! for, as PNG and SVG (plotters; text in egui's Ubuntu Light, so no system font is needed).

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf32;
use plotters::prelude::*;
use sim::signals::{self, PLOTTED_LEN};
use sim::{RecordError, Sample, TickSink, Workpiece};
use std::path::{Path, PathBuf};
use std::sync::Once;

/// One panel: a signal per variant (in the variant's colour) and an optional reference drawn
/// once, in grey (f_ref, v_c, the true normal).
#[derive(Clone, Copy, Debug)]
pub struct Panel {
    /// Title, with the thesis's figure numbers.
    pub title: &'static str,
    /// The signal plotted per variant (a name of `sim::signals`).
    pub signal: &'static str,
    /// The reference, if any.
    pub reference: Option<&'static str>,
}

/// The figures of one experiment: time panels, and whether the traversed path is drawn too.
#[derive(Clone, Copy, Debug)]
pub struct FigureSet {
    /// Time-series panels, top to bottom.
    pub panels: &'static [Panel],
    /// Title of the path panel, if there is one.
    pub path: Option<&'static str>,
}

const fn panel(
    title: &'static str,
    signal: &'static str,
    reference: Option<&'static str>,
) -> Panel {
    Panel {
        title,
        signal,
        reference,
    }
}

const FORCE: &str = "force_normal_n";
const F_REF: Option<&str> = Some("f_ref_n");
const VEL: &str = "tangent_velocity_m_s";
const V_C: Option<&str> = Some("v_c_m_s");
const THETA: &str = "theta_n_rad";
const TRUE_THETA: Option<&str> = Some("true_normal_rad");

const CUTOFF: &[Panel] = &[
    panel("Fig. 3.3: control torque τ1", "tau1_nm", None),
    panel("Fig. 3.3: control torque τ2", "tau2_nm", None),
    panel("Fig. 3.4: tooltip velocity", VEL, V_C),
];
const DOB_GAIN: &[Panel] = &[
    panel("Fig. 3.5: normal force tracking", FORCE, F_REF),
    panel("Fig. 3.6: velocity tracking", VEL, V_C),
    panel(
        "Fig. 3.7: estimated contact normal angle",
        THETA,
        TRUE_THETA,
    ),
];
const LEARNING_RATE: &[Panel] = &[
    panel("Fig. 3.8: measured tangent force", "force_tangent_n", None),
    panel(
        "Fig. 3.10: estimated contact normal angles",
        THETA,
        TRUE_THETA,
    ),
];
const CONTROLLERS: &[Panel] = &[
    panel("Fig. 3.12, 3.14: force tracking", FORCE, F_REF),
    panel("Fig. 3.13, 3.15: velocity tracking", VEL, V_C),
];
const FORCE_SPEED: &[Panel] = &[
    panel("Fig. 3.18, 3.22: force tracking", FORCE, F_REF),
    panel("Fig. 3.19, 3.23: velocity tracking", VEL, V_C),
    panel(
        "Fig. 3.20: estimated tangent disturbance",
        "tangent_disturbance_n",
        None,
    ),
    panel("θ_n estimated and true (Section 3.3.5)", THETA, TRUE_THETA),
];

/// The figures of each experiment of Section 3.3.
pub fn figures_of(experiment: &str) -> Option<FigureSet> {
    let (panels, path) = match experiment {
        "cutoff" => (CUTOFF, None),
        "dob-gain" => (DOB_GAIN, None),
        "learning-rate" => (LEARNING_RATE, Some("Fig. 3.9, 3.11: traversed path")),
        "controllers" => (CONTROLLERS, Some("Fig. 3.16, 3.17: traversed paths")),
        "force-speed" => (FORCE_SPEED, Some("Fig. 3.21, 3.24: traversed path")),
        _ => return None,
    };
    Some(FigureSet { panels, path })
}

/// A run kept for plotting: every plotted signal and the measured tip path, as f32.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// The variant's label.
    pub label: String,
    time_s: Vec<f32>,
    rows: Vec<[f32; PLOTTED_LEN]>,
    tip_mm: Vec<(f32, f32)>,
}

impl Trace {
    /// An empty trace for a variant.
    pub fn new(label: &str) -> Self {
        Self {
            label: label.to_string(),
            ..Self::default()
        }
    }

    fn column(&self, signal: &str) -> Option<usize> {
        signals::plotted().position(|(s, _)| s.name == signal)
    }
}

impl TickSink for Trace {
    fn push(&mut self, s: &Sample, _events: &[sim::RunEvent]) -> Result<(), RecordError> {
        self.time_s.push(s.tel.time_s as f32);
        let mut row = [0.0f32; PLOTTED_LEN];
        for (v, x) in row.iter_mut().zip(signals::plotted_row(s)) {
            *v = x as f32;
        }
        self.rows.push(row);
        if s.tick.is_multiple_of(sim::scene::PATH_EVERY_TICKS)
            && s.tel.phase == control::Phase::Tracking
        {
            self.tip_mm
                .push(((s.tel.tip_x_m * 1e3) as f32, (s.tel.tip_y_m * 1e3) as f32));
        }
        Ok(())
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        Ok(())
    }
}

/// Why the figures could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// A drawing or encoding failure.
    #[error("{}: cannot draw the figure: {message}", path.display())]
    Draw {
        /// The file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// The experiment has no figures.
    #[error("no figures for experiment {0:?}")]
    Unknown(String),
}

/// Variant colours (distinct on white, in order).
const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Writes an RGB image (8 bits a channel) as a PNG file.
fn write_png(path: &Path, (width, height): (u32, u32), rgb: &[u8]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())
}

/// Writes `<dir>/<stem>.png` and `.svg`; returns the two paths.
pub fn write(
    dir: &Path,
    stem: &str,
    title: &str,
    set: &FigureSet,
    traces: &[Trace],
    workpiece: &Workpiece,
) -> Result<Vec<PathBuf>, FigureError> {
    register_font();
    let rows = set.panels.len() + usize::from(set.path.is_some());
    let size = (1200u32, 280 * rows as u32 + 50);
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let fail = |path: &Path, e: &dyn std::fmt::Display| FigureError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    {
        // Drawn into memory and written with the `png` crate (the one Rerun's image stack
        // already builds), not plotters' own encoder, which would build a second `image`.
        let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            draw(&root, title, set, traces, workpiece).map_err(|e| fail(&png, &e))?;
            root.present().map_err(|e| fail(&png, &e))?;
        }
        write_png(&png, size, &rgb).map_err(|e| fail(&png, &e))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, title, set, traces, workpiece).map_err(|e| fail(&svg, &e))?;
        root.present().map_err(|e| fail(&svg, &e))?;
    }
    Ok(vec![png, svg])
}

/// Largest change a bar of `experiment beyond`'s figure shows, % (the table has the rest).
const BEYOND_CLIP_PCT: f32 = 100.0;

/// Colours of the variants of `experiment beyond`, in its order.
const BEYOND_COLOURS: [RGBColor; 6] = [
    RGBColor(110, 110, 110),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
];

/// The figure of `experiment beyond` (`beyond.png`, `beyond.svg` in `dir`): per operating
/// point, each compared metric's change against the thesis's fixed gains, one bar per variant.
pub fn write_beyond(
    dir: &Path,
    cells: &[sim::beyond::BeyondCell],
) -> Result<Vec<PathBuf>, FigureError> {
    register_font();
    let size = (1200u32, 3 * 300 + 50);
    let png = dir.join("beyond.png");
    let svg = dir.join("beyond.svg");
    let fail = |path: &Path, e: &dyn std::fmt::Display| FigureError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    {
        let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            draw_beyond(&root, cells).map_err(|e| fail(&png, &e))?;
            root.present().map_err(|e| fail(&png, &e))?;
        }
        write_png(&png, size, &rgb).map_err(|e| fail(&png, &e))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw_beyond(&root, cells).map_err(|e| fail(&svg, &e))?;
        root.present().map_err(|e| fail(&svg, &e))?;
    }
    Ok(vec![png, svg])
}

fn draw_beyond<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cells: &[sim::beyond::BeyondCell],
) -> DrawResult<DB> {
    use sim::beyond::{COMPARED, OPERATING_POINTS};
    root.fill(&WHITE)?;
    let root = root.titled(
        "Beyond the thesis: change against the thesis's fixed gains, % (lower is better; bars clipped at +/-100)",
        ("sans-serif", 24),
    )?;
    let areas = root.split_evenly((OPERATING_POINTS.len(), 1));
    let names = [
        "RMS t·v - v_c",
        "RMS force error",
        "contact loss",
        "torque chatter",
        "shape error",
    ];
    for (&(f_c, v_c), area) in OPERATING_POINTS.iter().zip(&areas) {
        let row: Vec<_> = cells
            .iter()
            .filter(|c| c.f_c_n == f_c && c.v_c_mm_s == v_c)
            .collect();
        let clip = |d: f64| (d as f32).clamp(-BEYOND_CLIP_PCT, BEYOND_CLIP_PCT);
        let (mut lo, mut hi) = (-10.0f32, 10.0f32);
        for c in &row {
            for &d in &c.change_pct {
                lo = lo.min(clip(d));
                hi = hi.max(clip(d));
            }
        }
        let pad = (hi - lo) * 0.08;
        let mut chart = ChartBuilder::on(area)
            .caption(format!("f_c {f_c} N, v_c {v_c} mm/s"), ("sans-serif", 20))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(56)
            // Room on the right for the legend.
            .build_cartesian_2d(
                0f32..COMPARED.len() as f32 + 1.9,
                (lo - 3.0 * pad)..(hi + pad),
            )?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .y_desc("%")
            .draw()?;
        // The metric under its group of bars.
        chart.draw_series(names.iter().enumerate().map(|(m, name)| {
            Text::new(
                name.to_string(),
                (m as f32 + 0.15, lo - 1.6 * pad),
                ("sans-serif", 15),
            )
        }))?;
        let n = row.len().max(1) as f32;
        let w = 0.8 / n;
        for (k, c) in row.iter().enumerate() {
            let colour = BEYOND_COLOURS[k % BEYOND_COLOURS.len()];
            let bars = c.change_pct.iter().enumerate().map(move |(m, &d)| {
                let x0 = m as f32 + 0.1 + w * k as f32;
                Rectangle::new([(x0, 0.0), (x0 + w * 0.9, clip(d))], colour.filled())
            });
            chart
                .draw_series(bars)?
                .label(format!("{} ({} stops)", c.variant, c.safety_stops))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    set: &FigureSet,
    traces: &[Trace],
    workpiece: &Workpiece,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 26))?;
    let rows = set.panels.len() + usize::from(set.path.is_some());
    let areas = root.split_evenly((rows, 1));
    for (p, area) in set.panels.iter().zip(&areas) {
        time_panel(area, p, traces)?;
    }
    if let (Some(t), Some(area)) = (set.path, areas.last()) {
        path_panel(area, t, traces, workpiece)?;
    }
    Ok(())
}

/// At most `2 * buckets` points of column `c`, keeping each bucket's minimum and maximum.
fn decimated(tr: &Trace, c: usize, buckets: usize) -> Vec<(f32, f32)> {
    let n = tr.rows.len();
    let per = n.div_ceil(buckets.max(1)).max(1);
    let mut out = Vec::with_capacity(2 * buckets);
    for i in (0..n).step_by(per) {
        let j = (i + per).min(n);
        let (mut lo, mut hi) = (i, i);
        for k in i..j {
            if tr.rows[k][c] < tr.rows[lo][c] {
                lo = k;
            }
            if tr.rows[k][c] > tr.rows[hi][c] {
                hi = k;
            }
        }
        for k in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            out.push((tr.time_s[k], tr.rows[k][c]));
        }
    }
    out
}

/// A labelled, coloured line.
type Series = (String, RGBColor, Vec<(f32, f32)>);

fn time_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    traces: &[Trace],
) -> DrawResult<DB> {
    let unit = signals::signal(p.signal)
        .and_then(|s| s.plot)
        .map_or("", |pl| pl.group.unit());
    // The reference first, so that the variants are drawn over it.
    let mut series: Vec<Series> = Vec::new();
    if let (Some(r), Some(tr)) = (p.reference, traces.first())
        && let Some(c) = tr.column(r)
    {
        let label = signals::signal(r)
            .and_then(|s| s.plot)
            .map_or(r, |pl| pl.label);
        series.push((
            label.to_string(),
            RGBColor(120, 120, 120),
            decimated(tr, c, 900),
        ));
    }
    for (i, tr) in traces.iter().enumerate() {
        if let Some(c) = tr.column(p.signal) {
            series.push((
                tr.label.clone(),
                COLOURS[i % COLOURS.len()],
                decimated(tr, c, 900),
            ));
        }
    }
    let (mut t0, mut t1, mut y0, mut y1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
    for (_, _, pts) in &series {
        for &(t, y) in pts {
            if y.is_finite() {
                t0 = t0.min(t);
                t1 = t1.max(t);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if t0 > t1 {
        (t0, t1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = ((y1 - y0) * 0.05).max(1e-3);
    let mut chart = ChartBuilder::on(area)
        .caption(p.title, ("sans-serif", 20))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1.max(t0 + 1e-3), (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(unit)
        .label_style(("sans-serif", 14))
        .draw()?;
    for (label, colour, pts) in series {
        line(&mut chart, pts, colour, 1, label)?;
    }
    legend(&mut chart)
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf32, RangedCoordf32>>;

/// A labelled line (the legend shows it 2 px wide at least).
fn line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pts: Vec<(f32, f32)>,
    colour: RGBColor,
    width: u32,
    label: String,
) -> DrawResult<DB> {
    chart
        .draw_series(LineSeries::new(pts, colour.stroke_width(width)))?
        .label(label)
        .legend(move |(x, y)| {
            PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(width.max(2)))
        });
    Ok(())
}

fn legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
}

fn path_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    traces: &[Trace],
    workpiece: &Workpiece,
) -> DrawResult<DB> {
    let outline: Vec<(f32, f32)> = sim::scene::outline_mm(&workpiece.contour)
        .into_iter()
        .map(|[x, y]| (x as f32, y as f32))
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
    for &(x, y) in outline.iter().chain(traces.iter().flat_map(|t| &t.tip_mm)) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    // Equal scales on both axes: widen the narrower range to the area's aspect.
    let (w, h) = area.dim_in_pixel();
    let aspect = (w.saturating_sub(80)) as f32 / (h.saturating_sub(70)).max(1) as f32;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let (mut rx, mut ry) = ((x1 - x0) / 2.0 + 10.0, (y1 - y0) / 2.0 + 10.0);
    if rx / ry > aspect {
        ry = rx / aspect;
    } else {
        rx = ry * aspect;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(60)
        .build_cartesian_2d((cx - rx)..(cx + rx), (cy - ry)..(cy + ry))?;
    chart
        .configure_mesh()
        .x_desc("x [mm]")
        .y_desc("y [mm]")
        .label_style(("sans-serif", 14))
        .draw()?;
    line(
        &mut chart,
        outline,
        RGBColor(120, 120, 120),
        3,
        "workpiece edge".into(),
    )?;
    for (i, tr) in traces.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let label = format!("{} (tool centre)", tr.label);
        line(&mut chart, tr.tip_mm.clone(), colour, 2, label)?;
    }
    legend(&mut chart)
}
