//! Helpers for the integration tests: run a shipped preset on the thesis workpiece and collect
//! what the claims of Section 3.3 are judged on.

use contourlab::{RunConfig, RunOutcome, run};
use control::Phase;
use sim::{PlantParams, Workpiece};

/// Arc length of "the corner towards the end of the contour" on the thesis workpiece, m:
/// first line 50 mm + fillet 60 mm × 75° + arc 250 mm.
pub const END_CORNER_S_M: f64 = 0.05 + 0.06 * 75.0 * core::f64::consts::PI / 180.0 + 0.25;

/// What one run gives the tests.
pub struct Observed {
    /// Metrics and counts of the run.
    pub outcome: RunOutcome,
    /// Seconds from the start of tracking until the measured tangent velocity first reached
    /// half the command (None if it never did).
    pub moving_after_s: Option<f64>,
    /// Longest stretch near the end corner (within 15 mm before it) with tangent velocity
    /// under 10% of v_c, s.
    pub corner_jam_s: f64,
}

/// Runs a shipped preset for `duration_secs` with noise seed `seed`.
pub fn run_preset(name: &str, seed: u64, duration_secs: f64) -> Observed {
    let cfg = RunConfig::preset(name).expect("shipped preset");
    let wp = Workpiece::thesis();
    let params = cfg.params_for(&wp);
    let v_c = params.velocity.v_c_mm_s * 1e-3;
    let mut start: Option<f64> = None;
    let mut moving: Option<f64> = None;
    let (mut jam, mut jam_max) = (0.0f64, 0.0f64);
    let outcome = run(
        &params,
        PlantParams::default(),
        &wp,
        duration_secs,
        seed,
        |t, truth| {
            if t.phase != Phase::Tracking {
                return;
            }
            let t0 = *start.get_or_insert(t.time_s);
            if moving.is_none() && t.tangent_velocity_m_s > 0.5 * v_c {
                moving = Some(t.time_s - t0);
            }
            let near = truth.s_m > END_CORNER_S_M - 0.015 && truth.s_m < END_CORNER_S_M + 0.002;
            if near && moving.is_some() && t.tangent_velocity_m_s < 0.1 * v_c {
                jam += 1e-3;
                jam_max = jam_max.max(jam);
            } else {
                jam = 0.0;
            }
        },
    );
    Observed {
        outcome,
        moving_after_s: moving,
        corner_jam_s: jam_max,
    }
}

/// Reads one scalar series of an `.rrd` file back with rerun's own decoder: every
/// `(sim_time in ns, value)` row of `entity`, sorted by time.
pub fn rrd_series(path: &std::path::Path, entity: &str) -> Vec<(i64, f64)> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("open rrd"));
    let mut rows = Vec::new();
    for msg in DecoderApp::decode_eager(file).expect("rrd header") {
        let LogMsg::ArrowMsg(store_id, arrow_msg) = msg.expect("decodable message") else {
            continue;
        };
        if store_id.kind() != rerun::StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow_msg).expect("chunk");
        if chunk.entity_path().to_string() != entity
            && chunk.entity_path().to_string() != format!("/{entity}")
        {
            continue;
        }
        let Some(times) = chunk
            .timelines()
            .get(&rerun::TimelineName::from("sim_time"))
        else {
            continue;
        };
        let values: Vec<f64> = chunk
            .iter_slices::<f64>(rerun::Scalars::descriptor_scalars().component)
            .flat_map(|s| s.to_vec())
            .collect();
        assert_eq!(values.len(), times.times_raw().len(), "one scalar per row");
        rows.extend(times.times_raw().iter().copied().zip(values));
    }
    rows.sort_by_key(|r| r.0);
    rows
}

/// Rows of a CSV recording (header excluded), split into fields.
pub fn csv_rows(path: &std::path::Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("read csv");
    let mut lines = text.lines();
    let header = lines.next().expect("header").to_string();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}
