//! `robosoc serve LOG` and `robosoc match --serve`: the match-analysis web app (spec
//! `system.md` §2.4–2.7) on the `net` crate's server, with statistics and charts computed by the
//! same code as `robosoc stats` and `robosoc plot`.

use robosoc_log::read_log;
use robosoc_net::{Analyst, Params, ReplayData, Shared};
use serde_json::Value;
use std::path::Path;
use std::sync::{Arc, Mutex, RwLock};

use crate::plot_cli::{chart_svg, ChartSpec};
use crate::stats_cli::{params_args, report, window, Recording};

/// Statistics and charts for the web app, caching the positions of the last source asked for
/// (a live match's cache is renewed as frames arrive).
#[derive(Default)]
pub struct WebAnalyst {
    cache: Mutex<Option<(String, usize, Arc<Recording>)>>,
}

impl WebAnalyst {
    fn recording(
        &self,
        d: &ReplayData,
        source: &str,
        preset: &str,
    ) -> Result<Arc<Recording>, String> {
        let key = format!("{source}/{preset}");
        let mut c = self
            .cache
            .lock()
            .map_err(|_| "statistics cache unavailable")?;
        if let Some((k, n, r)) = c.as_ref() {
            if *k == key && *n == d.frames.len() {
                return Ok(r.clone());
            }
        }
        let r = Arc::new(Recording::build(&d.meta, &d.frames, source, preset)?);
        *c = Some((key, d.frames.len(), r.clone()));
        Ok(r)
    }
}

impl Analyst for WebAnalyst {
    fn stats(&self, d: &ReplayData, p: &Params) -> Result<Value, String> {
        let args = params_args(Path::new(&d.label), p)?;
        let rec = self.recording(d, args.source(), args.preset())?;
        let (from, to) = window(&args, d.frame_rate())?;
        let r = report(&rec, &args, from, to).map_err(|e| e.1)?;
        serde_json::to_value(&r).map_err(|e| e.to_string())
    }

    fn chart(&self, d: &ReplayData, p: &Params) -> Result<String, String> {
        let spec = ChartSpec::from_params(p)?;
        chart_svg(&spec, Path::new(&d.label), &d.meta, &d.frames).map_err(|e| e.1)
    }
}

/// Starts the web app on `addr` for `data` and says where.
pub fn start(addr: &str, data: Shared) -> Result<robosoc_net::RunningServer, (u8, String)> {
    let srv =
        robosoc_net::start(addr, data, Arc::new(WebAnalyst::default())).map_err(|e| (1u8, e))?;
    eprintln!("serving http://{}/ (Ctrl-C to stop)", srv.addr());
    Ok(srv)
}

/// Runs `robosoc serve LOG`: loads the log and serves it until interrupted.
pub fn serve_log(log: &Path, addr: &str) -> Result<(), (u8, String)> {
    let contents =
        read_log(log).map_err(|e| (1u8, format!("cannot open log {}: {e}", log.display())))?;
    if contents.frames.is_empty() {
        return Err((1, format!("{}: the log has no frames", log.display())));
    }
    let label = log.display().to_string();
    let meta = contents.metadata.clone().unwrap_or_default();
    let data = Arc::new(RwLock::new(ReplayData::recorded(
        &label,
        meta,
        contents.frames,
    )));
    start(addr, data)?.wait().map_err(|e| (1, e))
}
