//! Writing outputs: files (created with their folder) and JSON, with errors as the CLI's
//! `String`s. The library's SVG renderers are called from here only.
use inertial_nav::svg::{error_cdf_svg, trajectory_svg, TrajectoryFigure};
use serde::Serialize;
use std::path::Path;

/// Creates the folder `dir` (and its parents); errors start with the folder.
pub fn create_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))
}

/// Writes an output file, creating its folder first.
pub fn write_text(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        create_dir(dir)?;
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Draws a trajectory figure and writes it as SVG.
pub fn write_trajectory_svg(path: &Path, fig: &TrajectoryFigure<'_>) -> Result<(), String> {
    write_text(path, &trajectory_svg(fig).map_err(|e| e.to_string())?)
}

/// Draws error CDF curves `(name, errors)` and writes them as SVG.
pub fn write_cdf_svg(path: &Path, title: &str, curves: &[(String, Vec<f64>)]) -> Result<(), String> {
    write_text(path, &error_cdf_svg(title, curves).map_err(|e| e.to_string())?)
}


/// `value` as one line of JSON.
pub fn json<T: Serialize + ?Sized>(value: &T) -> Result<String, String> {
    serde_json::to_string(value).map_err(|e| e.to_string())
}

/// `value` as indented JSON.
pub fn json_pretty<T: Serialize + ?Sized>(value: &T) -> Result<String, String> {
    serde_json::to_string_pretty(value).map_err(|e| e.to_string())
}
