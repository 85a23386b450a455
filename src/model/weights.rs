//! The model's weight file, read and checked: the safetensors layout (`training/weights_format.py`
//! writes it), every tensor little-endian f32, the LSTM's biases folded, a CRC-32 of the data.
//!
//! Layout: 8 bytes, the header's length `N` (little-endian u64); `N` bytes of JSON: for each
//! tensor `{"dtype": "F32", "shape": [...], "data_offsets": [begin, end]}`, and `__metadata__`
//! (`format` = `inertial-nav-weights`, `format_version` = `1`, `architecture` (`thesis-cnn-lstm`
//! or `cnn-lstm`), `n_out`, `window`,
//! `channels`, `pool` (1 when absent), `lstm_gates` = `ifgo`, `padding` = `causal-left`, `crc32` of the data section);
//! then the data. Every way a file can be wrong is a [`ModelError`], never a panic.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::arch::{Architecture, TensorSpec, CHANNELS};
use super::error::ModelError;

/// The `format` a weight file names.
pub const FORMAT: &str = "inertial-nav-weights";
/// The `format_version` this reader reads.
pub const FORMAT_VERSION: &str = "1";
/// The largest header accepted, bytes (the thesis network's is under 2 kB).
const MAX_HEADER: u64 = 1 << 20;

/// The tensors of a weight file, checked against the architecture it names.
#[derive(Debug, Clone)]
pub struct Weights {
    /// The architecture (its output count read from the file).
    pub arch: Architecture,
    /// The file's `__metadata__`.
    pub metadata: BTreeMap<String, String>,
    /// Every tensor of [`Architecture::tensors`], in that order: spec and values.
    pub tensors: Vec<(TensorSpec, Vec<f32>)>,
}

#[derive(Deserialize)]
struct Entry {
    dtype: String,
    shape: Vec<usize>,
    data_offsets: [usize; 2],
}

impl Weights {
    /// Reads a weight file's bytes and checks them: header, format, CRC-32, every tensor's dtype,
    /// shape and extent, no tensor missing or unexpected.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ModelError> {
        let len_bytes: [u8; 8] = bytes
            .get(..8)
            .and_then(|b| b.try_into().ok())
            .ok_or(ModelError::Truncated { what: "header length", needed: 8, found: bytes.len() })?;
        let n = u64::from_le_bytes(len_bytes);
        if n > MAX_HEADER {
            return Err(ModelError::Header(format!("header length {n} bytes is not plausible (not a weight file?)")));
        }
        let n = n as usize;
        let header = bytes
            .get(8..8 + n)
            .ok_or(ModelError::Truncated { what: "header", needed: 8 + n, found: bytes.len() })?;
        let header = std::str::from_utf8(header).map_err(|e| ModelError::Header(format!("not UTF-8: {e}")))?;
        let mut map: BTreeMap<String, serde_json::Value> =
            serde_json::from_str(header).map_err(|e| ModelError::Header(e.to_string()))?;
        let metadata: BTreeMap<String, String> = match map.remove("__metadata__") {
            Some(v) => serde_json::from_value(v).map_err(|e| ModelError::Header(format!("__metadata__: {e}")))?,
            None => return Err(ModelError::Header("no __metadata__".into())),
        };
        let field = |k: &str| metadata.get(k).map(String::as_str);
        if field("format") != Some(FORMAT) {
            return Err(ModelError::Header(format!("format {:?}, expected {FORMAT:?}", field("format"))));
        }
        if field("format_version") != Some(FORMAT_VERSION) {
            return Err(ModelError::Header(format!("format_version {:?}, expected {FORMAT_VERSION:?}", field("format_version"))));
        }
        for (k, v) in [("lstm_gates", "ifgo"), ("padding", "causal-left")] {
            if field(k) != Some(v) {
                return Err(ModelError::Header(format!("{k} {:?}, expected {v:?}", field(k))));
            }
        }
        let number = |k: &str| -> Result<usize, ModelError> {
            field(k).and_then(|v| v.parse().ok()).ok_or_else(|| ModelError::Header(format!("{k} missing or not a number")))
        };
        let (window, channels, n_out) = (number("window")?, number("channels")?, number("n_out")?);
        // `pool` is absent from the thesis network's files (written before pooling existed).
        let pool = if field("pool").is_some() { number("pool")? } else { 1 };
        let arch = Architecture::cnn_lstm(window, channels, pool, n_out).ok_or_else(|| {
            ModelError::Header(format!("window {window}, channels {channels}, pool {pool}, n_out {n_out}: not a usable network"))
        })?;
        match field("architecture") {
            Some("thesis-cnn-lstm") if arch.is_thesis() => {}
            Some("thesis-cnn-lstm") => {
                return Err(ModelError::Header(format!("thesis-cnn-lstm with window {window}, channels {channels}, pool {pool}: the thesis network is 200 × {CHANNELS}, no pooling")))
            }
            Some("cnn-lstm") => {}
            other => return Err(ModelError::Header(format!("architecture {other:?}, expected \"thesis-cnn-lstm\" or \"cnn-lstm\""))),
        }
        let data = &bytes[8 + n..];
        let crc = field("crc32").ok_or_else(|| ModelError::Header("crc32 missing".into()))?;
        let mut hasher = flate2::Crc::new();
        hasher.update(data);
        let found = format!("{:08x}", hasher.sum());
        if found != crc {
            return Err(ModelError::Corrupted { expected: crc.to_string(), found });
        }
        let specs = arch.tensors();
        let mut tensors = Vec::with_capacity(specs.len());
        for spec in specs {
            let v = map.remove(spec.name).ok_or(ModelError::MissingTensor(spec.name))?;
            let e: Entry = serde_json::from_value(v).map_err(|e| ModelError::Header(format!("{}: {e}", spec.name)))?;
            if e.dtype != "F32" {
                return Err(ModelError::Header(format!("{}: dtype {}, expected F32", spec.name, e.dtype)));
            }
            if e.shape != spec.shape {
                return Err(ModelError::Shape { name: spec.name, expected: spec.shape.clone(), found: e.shape });
            }
            let [begin, end] = e.data_offsets;
            if end < begin || end - begin != spec.len() * 4 {
                return Err(ModelError::Header(format!("{}: data_offsets {begin}..{end} hold not {} f32", spec.name, spec.len())));
            }
            let raw = data.get(begin..end).ok_or(ModelError::Truncated { what: spec.name, needed: 8 + n + end, found: bytes.len() })?;
            let values: Vec<f32> = raw.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(ModelError::Header(format!("{}: value {i} is not finite", spec.name)));
            }
            tensors.push((spec, values));
        }
        if let Some(name) = map.keys().next() {
            return Err(ModelError::Header(format!("unexpected tensor {name:?}")));
        }
        Ok(Weights { arch, metadata, tensors })
    }

    /// The values of the tensor named `name`.
    pub fn get(&self, name: &str) -> Option<&[f32]> {
        self.tensors.iter().find(|(s, _)| s.name == name).map(|(_, v)| v.as_slice())
    }
}
