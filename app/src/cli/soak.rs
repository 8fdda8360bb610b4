//! `contourlab soak`: the live loop, telemetry and recording for minutes under random edits,
//! faults, Resets and viewer connections, with the invariants checked all along
//! ([`contourlab::soak`]); one JSON summary on stdout, progress on stderr.

use super::{SetupArgs, out};
use anyhow::{Context, Result, bail};
use contourlab::soak::{SoakOptions, soak};
use sim::{PlantParams, RunSetup};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct SoakArgs {
    /// Wall-clock minutes to run.
    #[arg(long, default_value_t = 1.0)]
    minutes: f64,
    /// Seed of the random actions.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Simulated seconds per real second.
    #[arg(long, default_value_t = 1.0)]
    time_scale: f64,
    /// Mean wall seconds between random actions.
    #[arg(long, default_value_t = 1.0)]
    every: f64,
    /// Record into this folder and keep the files (default: a fresh temporary folder, removed
    /// at the end when the soak passed).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Also record in this format beside `.rrd`, CSV and events: mcap, mat or parquet.
    #[arg(long, value_name = "mcap|mat|parquet", value_parser = super::run::parse_extra_format)]
    record_format: Option<contourlab::formats::ExtraFormat>,
    /// Resident memory above which the soak fails, MiB.
    #[arg(long, default_value_t = 1024.0)]
    max_rss_mib: f64,
    /// Growth of resident memory after the first minute above which the soak fails, MiB a
    /// minute (the least-squares slope of its samples; soaks of two minutes or more).
    #[arg(long, default_value_t = 1.0)]
    max_growth_mib_per_min: f64,
    /// The gRPC port the viewer connects to while it is on.
    #[arg(long, default_value_t = 9878)]
    grpc_port: u16,
    /// No viewer connections (the other actions only).
    #[arg(long)]
    no_viewer: bool,
    #[command(flatten)]
    setup: SetupArgs,
}

pub(crate) fn soak_cmd(a: SoakArgs) -> Result<()> {
    if !(a.minutes > 0.0 && a.minutes.is_finite()) {
        bail!("--minutes {}: must be more than zero", a.minutes);
    }
    if !(0.1..=20.0).contains(&a.time_scale) {
        bail!("--time-scale {}: must be in [0.1, 20]", a.time_scale);
    }
    if !(a.every > 0.0 && a.every.is_finite()) {
        bail!("--every {}: must be more than zero seconds", a.every);
    }
    let cfg = a.setup.config()?;
    let plant = PlantParams::shipped()?;
    let wp = a.setup.workpiece(&plant)?;
    let setup = RunSetup::new(cfg.params, plant, wp, 1).with_faults(a.setup.fault_plan()?);
    let (dir, temporary) = match &a.record {
        Some(d) => (d.clone(), false),
        None => {
            let d = std::env::temp_dir().join(format!("contourlab-soak-{}", std::process::id()));
            std::fs::create_dir_all(&d).with_context(|| format!("{}", d.display()))?;
            // A soak records some 45 MB a minute: say where, so that the folder of a soak
            // that was killed (not stopped with Ctrl+C, which removes it) can be found.
            eprintln!(
                "recording into {} (removed at the end if the soak passes; --record DIR keeps it)",
                d.display()
            );
            (d, true)
        }
    };
    let summary = soak(
        SoakOptions {
            setup,
            seconds: a.minutes * 60.0,
            seed: a.seed,
            time_scale: a.time_scale,
            record_dir: dir.clone(),
            record_also: a.record_format,
            action_every_s: a.every,
            max_rss_mib: a.max_rss_mib,
            max_growth_mib_per_min: a.max_growth_mib_per_min,
            grpc_port: (!a.no_viewer).then_some(a.grpc_port),
        },
        |s| {
            eprintln!(
                "soak {:.0} s: {} ticks, {} recorded, {} edits, {} faults, {} resets, rss {:.0} MiB",
                s.wall_s,
                s.ticks_run,
                s.ticks_recorded,
                s.param_edits,
                s.faults.values().sum::<u64>(),
                s.resets,
                s.rss_mib_max
            );
        },
    )?;
    out!("{}", serde_json::to_string_pretty(&summary)?)?;
    if temporary && summary.ok {
        let _ = std::fs::remove_dir_all(&dir);
    }
    if !summary.ok {
        bail!(
            "soak failed: {}; the recording is in {}",
            summary.violations.join("; "),
            dir.display()
        );
    }
    Ok(())
}
