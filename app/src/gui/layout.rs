//! Window layouts: which plots are shown and in what order, the plot window, the plots'
//! checkboxes and the side panels' widths, saved to and loaded from a TOML file
//! (`gui --layout FILE`, the layout menu), and the last one restored at start.
//!
//! A layout file, as the window writes it:
//!
//! ```toml
//! # contourlab window layout
//! window_s = 30.0
//! show_previous = true
//! cursors = false
//! left_panel_px = 350.0
//! right_panel_px = 440.0
//!
//! [[plots]]
//! name = "force"
//! shown = true
//!
//! [[plots]]
//! name = "velocity"
//! shown = true
//! ```
//!
//! Every field may be left out (the window's default is kept). `plots` lists plot groups by
//! their names (`sim::signals::PlotGroup::name`) in the order they are drawn; groups it leaves
//! out follow, hidden. An unknown or repeated name, a value out of range or an unknown field
//! is refused with the file and the field named, and nothing changes.

use super::HISTORY_SECS;
use serde::{Deserialize, Serialize};
use sim::signals::PlotGroup;
use std::path::{Path, PathBuf};

/// Narrowest and widest side panel a layout may ask for, px.
pub const PANEL_PX: (f32, f32) = (120.0, 1600.0);

/// One plot of a layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotEntry {
    /// The plot group's name (`force`, `velocity`, ...).
    pub name: String,
    /// Whether it is drawn.
    pub shown: bool,
}

/// A window layout as its file holds it (every field optional).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Plot window, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window_s: Option<f64>,
    /// Whether the plots draw the previous run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub show_previous: Option<bool>,
    /// Whether the measurement cursors are shown.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cursors: Option<bool>,
    /// Width of the left panel (instruments), px.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_panel_px: Option<f32>,
    /// Width of the right panel (workspace, displays, metrics), px.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_panel_px: Option<f32>,
    /// The plots in drawing order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plots: Vec<PlotEntry>,
}

/// Why a layout file cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LayoutError {
    /// The file cannot be read.
    #[error("{path}: cannot read the layout")]
    Read {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Not a layout (bad TOML, an unknown field, a wrong type).
    #[error("{path}: not a layout file")]
    Parse {
        /// The file.
        path: String,
        /// The cause (with the line and the field).
        #[source]
        source: toml::de::Error,
    },
    /// A value the window cannot take.
    #[error("{path}: {field} = {value}: {why}")]
    Value {
        /// The file.
        path: String,
        /// The field.
        field: &'static str,
        /// The value found.
        value: String,
        /// What is accepted.
        why: String,
    },
    /// The layout cannot be written.
    #[error("{path}: cannot write the layout")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

/// The plots' part of a layout, checked: every group once, in drawing order, with whether it
/// is shown.
pub type PlotOrder = [(PlotGroup, bool); PlotGroup::ALL.len()];

impl Layout {
    /// Reads and checks a layout file.
    pub fn load(path: &Path) -> Result<Self, LayoutError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| LayoutError::Read {
            path: p.clone(),
            source,
        })?;
        let layout: Self = toml::from_str(&text).map_err(|source| LayoutError::Parse {
            path: p.clone(),
            source,
        })?;
        layout.check(&p)?;
        Ok(layout)
    }

    /// Writes the layout as TOML (replacing the file).
    pub fn save(&self, path: &Path) -> Result<(), LayoutError> {
        let write = |source| LayoutError::Write {
            path: path.display().to_string(),
            source,
        };
        let body = toml::to_string_pretty(self).map_err(|e| write(std::io::Error::other(e)))?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(write)?;
        }
        let body = body.trim_end();
        std::fs::write(path, format!("# contourlab window layout\n{body}\n")).map_err(write)
    }

    /// Checks the values against what the window takes (`path` names the file in errors).
    pub fn check(&self, path: &str) -> Result<(), LayoutError> {
        let bad = |field, value: String, why: String| LayoutError::Value {
            path: path.to_string(),
            field,
            value,
            why,
        };
        if let Some(w) = self.window_s
            && !(w.is_finite() && (1.0..=HISTORY_SECS).contains(&w))
        {
            return Err(bad(
                "window_s",
                w.to_string(),
                format!("the plot window is 1 to {HISTORY_SECS} s"),
            ));
        }
        for (field, px) in [
            ("left_panel_px", self.left_panel_px),
            ("right_panel_px", self.right_panel_px),
        ] {
            if let Some(px) = px
                && !(px.is_finite() && (PANEL_PX.0..=PANEL_PX.1).contains(&px))
            {
                return Err(bad(
                    field,
                    px.to_string(),
                    format!("a panel is {} to {} px wide", PANEL_PX.0, PANEL_PX.1),
                ));
            }
        }
        let names: Vec<&str> = PlotGroup::ALL.iter().map(|g| g.name()).collect();
        for (i, e) in self.plots.iter().enumerate() {
            if !names.contains(&e.name.as_str()) {
                return Err(bad(
                    "plots",
                    format!("{:?}", e.name),
                    format!("not a plot; the plots are {}", names.join(", ")),
                ));
            }
            if self.plots[..i].iter().any(|o| o.name == e.name) {
                return Err(bad(
                    "plots",
                    format!("{:?}", e.name),
                    "listed twice".to_string(),
                ));
            }
        }
        Ok(())
    }

    /// The plots in drawing order with whether each is shown: those the layout lists, in its
    /// order, then the groups it leaves out, hidden, in [`PlotGroup::ALL`] order. `None` when
    /// the layout says nothing of the plots.
    pub fn plot_order(&self) -> Option<PlotOrder> {
        if self.plots.is_empty() {
            return None;
        }
        let mut order: Vec<(PlotGroup, bool)> = self
            .plots
            .iter()
            .filter_map(|e| {
                PlotGroup::ALL
                    .iter()
                    .find(|g| g.name() == e.name)
                    .map(|g| (*g, e.shown))
            })
            .collect();
        for g in PlotGroup::ALL {
            if !order.iter().any(|(o, _)| *o == g) {
                order.push((g, false));
            }
        }
        order.try_into().ok()
    }
}

/// Where the window keeps its last layout: `$CONTOURLAB_CONFIG_DIR/layout.toml`, else
/// `$XDG_CONFIG_HOME/contourlab/layout.toml`, else `~/.config/contourlab/layout.toml`; `None`
/// without any of these variables.
pub fn last_layout_path() -> Option<PathBuf> {
    let var = |k| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    if let Some(d) = var("CONTOURLAB_CONFIG_DIR") {
        return Some(d.join("layout.toml"));
    }
    let base = var("XDG_CONFIG_HOME").or_else(|| var("HOME").map(|h| h.join(".config")))?;
    Some(base.join("contourlab").join("layout.toml"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Layout, LayoutError> {
        let l: Layout = toml::from_str(text).map_err(|source| LayoutError::Parse {
            path: "l.toml".into(),
            source,
        })?;
        l.check("l.toml")?;
        Ok(l)
    }

    #[test]
    fn a_layout_round_trips_through_its_file() {
        let l = Layout {
            window_s: Some(12.5),
            show_previous: Some(false),
            cursors: Some(true),
            left_panel_px: Some(400.0),
            right_panel_px: Some(380.0),
            plots: vec![
                PlotEntry {
                    name: "velocity".into(),
                    shown: true,
                },
                PlotEntry {
                    name: "force".into(),
                    shown: false,
                },
            ],
        };
        let dir = std::env::temp_dir().join(format!("contourlab-layout-{}", std::process::id()));
        let path = dir.join("sub").join("l.toml");
        l.save(&path).unwrap();
        assert_eq!(Layout::load(&path).unwrap(), l);
        let order = l.plot_order().unwrap();
        assert_eq!(order[0], (PlotGroup::Velocity, true));
        assert_eq!(order[1], (PlotGroup::NormalForce, false));
        // The groups left out follow, hidden, each once.
        assert!(order[2..].iter().all(|(_, shown)| !shown));
        for g in PlotGroup::ALL {
            assert_eq!(order.iter().filter(|(o, _)| *o == g).count(), 1);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_layouts_name_the_field_and_why() {
        let e = |t: &str| sim::report(&parse(t).unwrap_err());
        assert!(e("window_s = 0.5").contains("window_s = 0.5: the plot window is 1 to 300 s"));
        assert!(e("left_panel_px = 5").contains("left_panel_px = 5"));
        let unknown = e("plots = [{ name = \"forces\", shown = true }]");
        assert!(
            unknown.contains("\"forces\": not a plot; the plots are force,"),
            "{unknown}"
        );
        assert!(
            e("plots = [{ name = \"force\", shown = true }, { name = \"force\", shown = false }]")
                .contains("listed twice")
        );
        let field = e("windows = 3");
        assert!(
            field.contains("l.toml: not a layout file") && field.contains("windows"),
            "{field}"
        );
        assert!(parse("").unwrap().plot_order().is_none());
    }
}
