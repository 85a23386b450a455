//! The learned methods' models: the shipped ones (embedded in the binary from `models/`) and
//! model files given with `--model FILE.json` (the metadata; its weight file beside it).
use inertial_nav::model::learned_model::LearnedModel;
use inertial_nav::model::metadata::Metadata;
use inertial_nav::nav::LearnedMethod;
use std::path::Path;
use std::sync::Arc;

const DL_VELOCITY: (&[u8], &str) = (include_bytes!("../../../models/dl-velocity.safetensors"), include_str!("../../../models/dl-velocity.json"));
const DL_HEADING: (&[u8], &str) = (include_bytes!("../../../models/dl-heading.safetensors"), include_str!("../../../models/dl-heading.json"));

/// The shipped model of `method`.
pub fn shipped(method: LearnedMethod) -> Result<Arc<LearnedModel>, String> {
    let (w, m) = match method {
        LearnedMethod::DlVelocity => DL_VELOCITY,
        LearnedMethod::DlHeading => DL_HEADING,
    };
    LearnedModel::load(w, m).map(Arc::new).map_err(|e| format!("shipped model {}: {e}", method.name()))
}

/// The model whose metadata is `path` (its weight file is the metadata's `weights.file`, in
/// the same folder), and the learned method its output is for.
pub fn load(path: &Path) -> Result<(LearnedMethod, Arc<LearnedModel>), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let json = std::fs::read_to_string(path).map_err(|e| err(&e))?;
    let meta = Metadata::from_json(&json).map_err(|e| err(&e))?;
    let w_path = path.parent().unwrap_or(Path::new(".")).join(&meta.weights.file);
    let weights = std::fs::read(&w_path).map_err(|e| format!("{}: {e}", w_path.display()))?;
    let model = LearnedModel::load(&weights, &json).map_err(|e| err(&e))?;
    let method = LearnedMethod::for_output(model.semantics())
        .ok_or_else(|| err(&"the model's output has no navigation meaning (output.semantics)"))?;
    Ok((method, Arc::new(model)))
}
