//! `contourlab serve` and `contourlab view`: the Rerun web viewer hosted by contourlab.

use super::out;
use anyhow::{Result, anyhow, bail};
use contourlab::rt::RtConfig;
use contourlab::telemetry::{ViewerTarget, stream_check};
use contourlab::web::{self, DEFAULT_GRPC_PORT, DEFAULT_WEB_PORT, WebViewer};
use sim::{PlantParams, RunSetup};
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args)]
pub(crate) struct ServeArgs {
    #[command(flatten)]
    setup: super::SetupArgs,
    /// Time scale (simulated s per real s, 0.1 to 20).
    #[arg(long, default_value_t = 1.0)]
    time_scale: f64,
    /// Port of the web viewer (HTTP, on 127.0.0.1).
    #[arg(long, default_value_t = DEFAULT_WEB_PORT)]
    web_port: u16,
    /// Port of the data stream (gRPC, on 127.0.0.1).
    #[arg(long, default_value_t = DEFAULT_GRPC_PORT)]
    grpc_port: u16,
    /// Start the run at once (without it the arm waits at home, drawn in the viewer).
    #[arg(long)]
    start: bool,
    /// Also record into this folder (it must exist), as the window's Record does.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Also record in this format beside `.rrd`, CSV and events: mcap, mat or parquet.
    #[arg(long, value_name = "mcap|mat|parquet", requires = "record", value_parser = super::run::parse_extra_format)]
    record_format: Option<contourlab::formats::ExtraFormat>,
    /// Geometry rate of the stream, Hz (time series are always at 1 kHz).
    #[arg(long, default_value_t = 50.0)]
    geometry_hz: f64,
    /// Stop serving after this many wall-clock seconds (default: until Ctrl+C).
    #[arg(long)]
    seconds: Option<f64>,
    /// Print a JSON line every SECS seconds: wall and simulated time, the live stream's and
    /// the loop's counters, memory (as `stream-check --report`).
    #[arg(long, value_name = "SECS")]
    report: Option<f64>,
}

pub(crate) fn serve_cmd(a: ServeArgs) -> Result<()> {
    if !(0.1..=20.0).contains(&a.time_scale) {
        bail!("--time-scale {}: must be in [0.1, 20]", a.time_scale);
    }
    if a.web_port == a.grpc_port {
        bail!(
            "--web-port and --grpc-port are both {}: they must differ",
            a.web_port
        );
    }
    let loaded = a.setup.config()?;
    let plant = PlantParams::shipped()?;
    let workpiece = a.setup.workpiece(&plant)?;
    if let Some(d) = &a.record {
        sim::sink::check_folder(d).map_err(|e| anyhow!(sim::report(&e)))?;
    }
    // Both ports are checked before anything runs; the web viewer serves from here on.
    web::check_port("gRPC", a.grpc_port).map_err(|e| anyhow!("--grpc-port: {e}"))?;
    let viewer =
        WebViewer::host(a.web_port, a.grpc_port, false).map_err(|e| anyhow!("--web-port: {e}"))?;
    let cfg = RtConfig {
        time_scale: a.time_scale,
        autostart: a.start,
        ..RtConfig::new(
            RunSetup::new(loaded.params, plant, workpiece, 1).with_faults(a.setup.fault_plan()?),
        )
    };
    out!("web viewer: {}", viewer.url())?;
    out!(
        "data: {} (also for `rerun --connect`); Ctrl+C stops",
        web::proxy_url(a.grpc_port)
    )?;
    let seconds = a.seconds.unwrap_or(f64::INFINITY);
    let (last, st) = stream_check(
        cfg,
        ViewerTarget::Serve {
            grpc_port: a.grpc_port,
        },
        a.record.map(|dir| contourlab::telemetry::RecordTo {
            dir,
            also: a.record_format,
        }),
        a.geometry_hz,
        seconds,
        a.report.unwrap_or(10.0).max(0.1),
        |r| {
            if a.report.is_some() {
                let _ = out!("{}", serde_json::to_string(r).unwrap_or_default());
            }
        },
    )?;
    out!(
        "served {} ticks ({} s simulated), {} live drops, resident {:.0} MiB",
        last.ticks,
        last.ticks as f64 * 1e-3,
        last.live_drops,
        last.rss_mib
    )?;
    drop(viewer);
    super::checks::report_recording(st.recording)
}

#[derive(clap::Args)]
pub(crate) struct ViewArgs {
    /// The recording (`.rrd`, as `run --save` or the window's Record write it); a recording
    /// written in parts is named by its first (`run.rrd` serves `run.2.rrd`, ... too).
    file: PathBuf,
    /// Port of the web viewer (HTTP, on 127.0.0.1).
    #[arg(long, default_value_t = DEFAULT_WEB_PORT)]
    web_port: u16,
    /// Port the recording is served on (gRPC, on 127.0.0.1).
    #[arg(long, default_value_t = DEFAULT_GRPC_PORT)]
    grpc_port: u16,
    /// Stop serving after this many wall-clock seconds (default: until Ctrl+C).
    #[arg(long)]
    seconds: Option<f64>,
}

pub(crate) fn view_cmd(a: ViewArgs) -> Result<()> {
    if a.web_port == a.grpc_port {
        bail!(
            "--web-port and --grpc-port are both {}: they must differ",
            a.web_port
        );
    }
    let served = web::serve_recording(&a.file, a.grpc_port)?;
    let viewer =
        WebViewer::host(a.web_port, a.grpc_port, false).map_err(|e| anyhow!("--web-port: {e}"))?;
    out!("web viewer: {}", viewer.url())?;
    out!(
        "serving {} ({} messages) on {}; Ctrl+C stops",
        contourlab::rerun_log::parts_label(&a.file, served.parts),
        served.messages,
        web::proxy_url(a.grpc_port)
    )?;
    let start = std::time::Instant::now();
    let seconds = a.seconds.unwrap_or(f64::INFINITY);
    while start.elapsed().as_secs_f64() < seconds && !contourlab::interrupted() {
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(viewer);
    drop(served);
    Ok(())
}
