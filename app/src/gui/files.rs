//! Parameter sets in and out of the window: shipped presets and parameter files loaded onto the
//! panel (and sent), the panel's set saved as a file, and what differs from the loaded set.

use super::{ActionError, Workbench};
use control::PARAMS;
use sim::RunConfig;
use std::path::PathBuf;

impl Workbench {
    /// Loads a shipped preset and sends it.
    pub fn load_preset(&mut self, name: &str) -> Result<(), ActionError> {
        let cfg = RunConfig::preset(name)?;
        self.load(cfg, format!("preset {name}"))
    }

    /// Loads a parameter file and sends it; a bad file changes nothing and says why.
    pub fn load_file(&mut self, path: &str) -> Result<(), ActionError> {
        let cfg = RunConfig::load(&PathBuf::from(path))?;
        self.load(cfg, format!("file {path}"))
    }

    fn load(&mut self, cfg: RunConfig, what: String) -> Result<(), ActionError> {
        self.apply(cfg.params)?;
        self.loaded = cfg;
        self.log(self.now_s(), format!("loaded {what}"));
        Ok(())
    }

    /// Saves the panel's set as a parameter file (refuses to overwrite unless `overwrite`).
    pub fn save_file(&mut self, path: &str, overwrite: bool) -> Result<(), ActionError> {
        let p = PathBuf::from(path);
        if p.exists() && !overwrite {
            return Err(ActionError::Exists { path: path.into() });
        }
        let text = sim::to_toml(&self.loaded.meta.label, &self.edited).map_err(|source| {
            ActionError::Serialise {
                path: path.into(),
                source,
            }
        })?;
        std::fs::write(&p, text).map_err(|source| ActionError::Write {
            path: path.into(),
            source,
        })?;
        self.log(self.now_s(), format!("saved {path}"));
        Ok(())
    }

    /// Values on the panel that differ from the loaded set: (symbol, loaded, panel, unit), and
    /// the tangent law if it differs.
    pub fn differences(&self) -> Vec<(String, String, String)> {
        let base = self.loaded.params;
        let mut d: Vec<_> = PARAMS
            .iter()
            .filter(|f| (f.get)(&base) != (f.get)(&self.edited))
            .map(|f| {
                (
                    f.symbol.to_string(),
                    format!("{}", (f.get)(&base)),
                    format!("{} {}", (f.get)(&self.edited), f.unit),
                )
            })
            .collect();
        let (a, b) = (base.velocity.controller, self.edited.velocity.controller);
        if a != b {
            d.push((
                "tangent controller".into(),
                a.label().into(),
                b.label().into(),
            ));
        }
        d
    }
}
