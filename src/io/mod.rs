//! File formats read and written by the tools (text in, plain model types out).

pub mod road_csv;

use crate::road::RoadSamples;
use std::path::Path;

/// Load a road profile from a file: a CSV (see [`road_csv`]) or an MCAP recording (`.mcap`:
/// the road heights its `State` or `RoadProfile` messages carry, see
/// [`crate::analysis::road_samples`]). Errors name the file.
pub fn load_road_file(path: &Path) -> anyhow::Result<RoadSamples> {
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mcap")) {
        let rec = crate::analysis::read(path)?;
        return crate::analysis::road_samples(&rec).map_err(|e| anyhow::anyhow!("road file {}: {e}", path.display()));
    }
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("cannot read road file {}: {e}", path.display()))?;
    road_csv::parse_road_csv(&text).map_err(|e| anyhow::anyhow!("road file {}: {e}", path.display()))
}
