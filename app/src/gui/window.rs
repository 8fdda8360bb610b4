//! The eframe window around the [`Workbench`]: its options, opening it, and its per-frame
//! logic (Ctrl+C, polling the loop, the `--report` lines).

use super::{HISTORY_SECS, Workbench, report};
use crate::rt::Command;
use crate::telemetry::ViewerTarget;
use sim::{PlantParams, RunConfig, Workpiece};
use std::sync::Arc;

/// eframe wrapper.
pub struct WorkbenchApp {
    /// The workbench.
    pub bench: Workbench,
    /// Print frame rate and loop health to stdout every this many seconds (`gui --report`).
    pub report_every_s: Option<f64>,
    last_report_s: f64,
}

impl eframe::App for WorkbenchApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        if crate::interrupted() {
            // Ctrl+C in the terminal: close the window like the close button would.
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        self.bench.poll();
        if self.bench.exit_requested {
            // `--exit-at-end`: the run ended (its summary written, if asked).
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        let t = ctx.input(|i| i.time);
        self.bench.frame(t);
        if let Some(every) = self.report_every_s
            && t - self.last_report_s >= every
        {
            self.last_report_s = t;
            if let Err(e) = report::write_report(&mut std::io::stdout().lock(), &self.bench, t) {
                // Nobody reads the lines any more: reporting stops. A reader that went away
                // (`contourlab gui --report 1 | head`) closes the window, as the command line
                // exits quietly then; another failure is said once on stderr.
                self.report_every_s = None;
                if e.kind() == std::io::ErrorKind::BrokenPipe {
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                } else {
                    use std::io::Write as _;
                    let _ = writeln!(std::io::stderr(), "--report stopped: {e}");
                }
            }
        }
        // The loop runs on; redraw continuously so the plots move.
        ctx.request_repaint();
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.bench.ui(ui);
    }

    fn on_exit(&mut self, _gl: Option<&eframe::glow::Context>) {
        self.bench.shutdown();
        // The layout is restored at the next start (`--layout` overrides it).
        if let Some(path) = super::layout::last_layout_path()
            && let Err(e) = self.bench.layout().save(&path)
        {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), "{}", sim::report(&e));
        }
    }
}

/// How the window opens.
pub struct WindowOptions {
    /// Print the frame rate and the loop's health to stdout this often, s.
    pub report_every_s: Option<f64>,
    /// Plot window at start, s (default: the layout's, else 30 s).
    pub window_s: Option<f64>,
    /// The layout to start with (`--layout`, already checked); `None`: the last window's
    /// ([`super::layout::last_layout_path`]), if there is one.
    pub layout: Option<super::Layout>,
    /// Pacing at start.
    pub time_scale: f64,
    /// The live Rerun target.
    pub viewer: ViewerTarget,
    /// The parameter set loaded at start (default: the default preset).
    pub loaded: Option<RunConfig>,
    /// The workpiece (default: the thesis piece).
    pub workpiece: Option<Arc<Workpiece>>,
    /// Press Start at launch.
    pub start: bool,
    /// Faults planned for the run (`--fault`).
    pub faults: sim::FaultPlan,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Write the run's metrics (its summary, the keys of `run --json`'s `metrics`) to this file
    /// when it ends.
    pub summary: Option<std::path::PathBuf>,
    /// Close the window when the run ends.
    pub exit_at_end: bool,
}

/// Opens the window on the given (default: the default preset's) parameters, the shipped rig
/// and the given (default: the thesis) workpiece; blocks until it is closed (the loop ends
/// with it).
pub fn run_window(opts: WindowOptions) -> anyhow::Result<()> {
    let loaded = match opts.loaded {
        Some(c) => c,
        None => RunConfig::preset(sim::DEFAULT_PRESET)?,
    };
    let plant = PlantParams::shipped()?;
    let workpiece = match opts.workpiece {
        Some(w) => w,
        None => Arc::new(Workpiece::thesis()?.clone()),
    };
    let mut bench = Workbench::with_seed(loaded, plant, workpiece, true, opts.viewer, opts.seed)?;
    bench.summary_path = opts.summary;
    bench.exit_at_end = opts.exit_at_end;
    match opts.layout {
        Some(l) => bench.apply_layout(&l),
        None => {
            if let Some(path) = super::layout::last_layout_path().filter(|p| p.exists())
                && let Err(e) = bench.load_layout(&path)
            {
                // The last window's layout is a convenience: a bad one is said and kept aside
                // (the window writes its layout there again when it closes).
                let aside = path.with_extension("toml.bad");
                let kept = match std::fs::rename(&path, &aside) {
                    Ok(()) => format!("kept as {}", aside.display()),
                    Err(r) => format!("cannot move it aside: {r}"),
                };
                bench.log.push(
                    0.0,
                    crate::telemetry::NoticeLevel::Warning,
                    format!("last layout not restored: {}; {kept}", sim::report(&e)),
                );
            }
        }
    }
    if let Some(w) = opts.window_s {
        bench.plots.window_s = w.clamp(1.0, HISTORY_SECS);
    }
    if opts.time_scale != 1.0 {
        bench.command(Command::SetTimeScale(opts.time_scale));
    }
    if !opts.faults.is_empty() {
        bench.set_fault_plan(opts.faults);
    }
    if opts.start {
        bench.command(Command::Start);
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title("contourlab"),
        ..Default::default()
    };
    let report_every_s = opts.report_every_s;
    eframe::run_native(
        "contourlab",
        options,
        Box::new(move |_cc| {
            Ok(Box::new(WorkbenchApp {
                bench,
                report_every_s,
                last_report_s: 0.0,
            }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}
