//! `gui --report SECS`: two lines for scripts every SECS, the frame rate and the loop's health,
//! then what the run is doing. They are written, not printed, so that a reader that went away
//! (`contourlab gui --report 1 | head`) is an error the window handles, not a broken-pipe panic.

use super::Workbench;
use std::io::{self, Write};

/// Writes the report's two lines for window time `t` (s) to `out`.
pub(super) fn write_report(out: &mut impl Write, bench: &Workbench, t: f64) -> io::Result<()> {
    let st = &bench.link.stats;
    writeln!(
        out,
        "t={t:.0}s fps={:.0} history={} window={:.0}s ticks={} tick_compute_p99_us={:.0} tick_compute_max_us={:.0} wake_lateness_p99_us={:.0} missed_ticks={} telemetry_drops={} tick_allocations={}",
        bench.top.fps,
        bench.run.history.len(),
        bench.plots.window_s,
        st.ticks,
        st.tick_compute_p99_us,
        st.tick_compute_max_us,
        st.wake_lateness_p99_us,
        st.missed_ticks,
        st.telemetry_drops,
        st.tick_allocations
            .map_or_else(|| "not counted".to_string(), |n| n.to_string())
    )?;
    // What the run is doing, for scripts:
    // phase="tracking" end_reached=false stop_kind=none stop=none.
    let tel = bench.run.last.as_ref().map(|s| &s.tel);
    let stop = tel.and_then(|t| t.stop);
    writeln!(
        out,
        "t={t:.0}s phase={:?} end_reached={} stop_kind={} stop={}",
        tel.map_or("idle", |t| t.phase.label()),
        stop.is_some_and(|s| s.kind() == control::StopKind::EndOfContour),
        stop.map_or("none", |s| s.kind().name()),
        stop.map_or_else(|| "none".to_string(), |s| format!("{:?}", s.to_string()))
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::{PlantParams, RunConfig, Workpiece};
    use std::sync::Arc;

    /// A reader that went away.
    struct ClosedPipe;

    impl Write for ClosedPipe {
        fn write(&mut self, _: &[u8]) -> io::Result<usize> {
            Err(io::ErrorKind::BrokenPipe.into())
        }

        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn the_report_is_two_lines_and_a_closed_pipe_is_an_error() {
        let cfg = RunConfig::preset(sim::DEFAULT_PRESET).unwrap();
        let wp = Arc::new(Workpiece::thesis().unwrap().clone());
        let mut bench = Workbench::with(cfg, PlantParams::shipped().unwrap(), wp, false).unwrap();
        let mut out = Vec::new();
        write_report(&mut out, &bench, 3.0).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(lines[0].starts_with("t=3s fps="), "{text}");
        assert_eq!(
            lines[1],
            "t=3s phase=\"idle\" end_reached=false stop_kind=none stop=none"
        );
        let e = write_report(&mut ClosedPipe, &bench, 3.0).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::BrokenPipe);
        bench.shutdown();
    }
}
