// Model parity and bad-input checks, shared by the native and the wasm test suites.
// (Included with `include!` so that both compile the same assertions.)
use inertial_nav::model::error::ModelError;
use inertial_nav::model::network::Network;
use inertial_nav::model::weights::Weights;

/// The untrained parity fixture's weight file, its metadata, and onnxruntime's outputs.
const WEIGHTS: &[u8] = include_bytes!("../../models/thesis-untrained.safetensors");
const METADATA: &str = include_str!("../../models/thesis-untrained.json");
const FIXTURE: &str = include_str!("../fixtures/model_parity.json");

/// Every model in `models/` with its fixture: (name, weights, metadata, onnxruntime's outputs).
const MODELS: [(&str, &[u8], &str, &str); 3] = [
    ("thesis-untrained", WEIGHTS, METADATA, FIXTURE),
    (
        "dl-velocity",
        include_bytes!("../../models/dl-velocity.safetensors"),
        include_str!("../../models/dl-velocity.json"),
        include_str!("../fixtures/dl-velocity_parity.json"),
    ),
    (
        "dl-heading",
        include_bytes!("../../models/dl-heading.safetensors"),
        include_str!("../../models/dl-heading.json"),
        include_str!("../fixtures/dl-heading_parity.json"),
    ),
];

/// One case of a fixture: its name, the input window (time-major), onnxruntime's outputs.
fn parity_cases(fixture: &str) -> Vec<(String, Vec<f32>, Vec<f32>)> {
    let v: serde_json::Value = serde_json::from_str(fixture).unwrap();
    v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let input = c["input"].as_array().unwrap().iter().flat_map(|row| {
                row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect::<Vec<_>>()
            });
            let output = c["output"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32);
            (c["name"].as_str().unwrap().to_string(), input.collect(), output.collect())
        })
        .collect()
}

/// Both engines' outputs on every shipped weight file equal onnxruntime's on the ONNX file it was
/// converted from to 1e-4, and each other's to 1e-5 on the fixtures and on windows far outside
/// the standardised range (the activations saturate); a scratch reused across windows gives the
/// outputs of a fresh one. Returns the largest difference from onnxruntime. Without the `tract`
/// feature (`npm test`'s native build), the fused engine alone, and tract is refused by name.
pub fn model_parity() -> f32 {
    use inertial_nav::model::network::Engine;
    let mut worst = 0f32;
    #[cfg_attr(not(feature = "tract"), allow(unused_mut))]
    let mut worst_engines = 0f32;
    for (model, weights, metadata, fixture) in MODELS {
        let fused = Network::load_with(weights, Some(metadata), Engine::Fused).unwrap();
        #[cfg(feature = "tract")]
        let tract = Network::load_with(weights, Some(metadata), Engine::Tract).unwrap();
        #[cfg(feature = "tract")]
        assert_eq!((fused.engine(), tract.engine()), (Engine::Fused, Engine::Tract));
        #[cfg(not(feature = "tract"))]
        assert_eq!(Network::load_with(weights, Some(metadata), Engine::Tract).err(), Some(ModelError::EngineUnavailable("tract")));
        #[cfg(feature = "tract")]
        let engines = [&fused, &tract];
        #[cfg(not(feature = "tract"))]
        let engines = [&fused];
        assert_eq!(Network::load(weights, Some(metadata)).unwrap().engine(), Engine::Fused, "the default");
        // Two outputs, four for the shipped velocity model (velocity, speed, the speed's log variance).
        assert_eq!(fused.n_out(), if model == "dl-velocity" { 4 } else { 2 });
        let cases = parity_cases(fixture);
        assert_eq!(cases.len(), 3);
        let mut scratch = fused.scratch();
        for (name, input, expected) in &cases {
            for net in engines {
                let got = net.run(input).unwrap();
                assert_eq!(got.len(), expected.len(), "{model} {name}");
                for (g, e) in got.iter().zip(expected) {
                    let d = (g - e).abs();
                    assert!(d <= 1e-4, "{model} {name} {:?}: {got:?}, onnxruntime {expected:?}", net.engine());
                    worst = worst.max(d);
                }
            }
        }
        // Synthetic windows: a smooth walk-like one, and one of ±5-20 σ values.
        let n = fused.architecture().window * fused.architecture().in_channels;
        let smooth: Vec<f32> = (0..n).map(|i| (i as f32 * 0.013).sin() * 1.5).collect();
        let wild: Vec<f32> = (0..n).map(|i| ((i * 7919 % 1000) as f32 / 50.0 - 10.0) * if i % 3 == 0 { 2.0 } else { 0.5 }).collect();
        let windows: Vec<&[f32]> = cases.iter().map(|c| c.1.as_slice()).chain([smooth.as_slice(), wild.as_slice()]).collect();
        for w in windows {
            let f = fused.run(w).unwrap();
            let mut reused = vec![0.0; fused.n_out()];
            fused.run_with(&mut scratch, w, &mut reused).unwrap();
            assert_eq!(f, reused, "{model}: a reused scratch carries nothing over");
            #[cfg(feature = "tract")]
            {
                let t = tract.run(w).unwrap();
                for (a, b) in f.iter().zip(&t) {
                    let d = (a - b).abs();
                    assert!(d <= 1e-5, "{model}: fused {f:?}, tract {t:?}");
                    worst_engines = worst_engines.max(d);
                }
            }
        }
    }
    eprintln!("model parity: engines vs onnxruntime {worst:.1e}, fused vs tract {worst_engines:.1e}");
    worst
}

/// The trained models load as navigation methods; their metadata must match them.
pub fn shipped_models_load() {
    use inertial_nav::model::learned_model::LearnedModel;
    use inertial_nav::model::metadata::OutputSemantics;
    let velocity = LearnedModel::load(MODELS[1].1, MODELS[1].2).unwrap();
    assert_eq!(velocity.semantics(), OutputSemantics::VelocitySpeedVarYawFrame);
    assert!(!velocity.needs_magnetometer(), "the shipped default needs only what a browser has");
    let heading = LearnedModel::load(MODELS[2].1, MODELS[2].2).unwrap();
    assert_eq!(heading.semantics(), OutputSemantics::HeadingCosSin);
    // Metadata of one model with the weights of the other: refused at load time.
    assert!(LearnedModel::load(MODELS[1].1, MODELS[2].2).is_err());
    assert!(LearnedModel::load(MODELS[2].1, MODELS[1].2).is_err());
    // Window, channels, rate or median that the network cannot take: refused.
    let meta: serde_json::Value = serde_json::from_str(MODELS[1].2).unwrap();
    for (key, v) in [("window", serde_json::json!(100)), ("rate_hz", serde_json::json!(0.0)), ("stride", serde_json::json!(0))] {
        let mut m = meta.clone();
        m[key] = v;
        let e = LearnedModel::load(MODELS[1].1, &m.to_string()).unwrap_err();
        assert!(matches!(e, ModelError::Metadata(_)), "{key}: {e}");
    }
    let mut m = meta.clone();
    m["channels"] = serde_json::json!(["acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "mag_z"]);
    assert!(LearnedModel::load(MODELS[1].1, &m.to_string()).is_err(), "channel order");
    let mut m = meta.clone();
    m["preprocessing"]["median_filter"]["kernel"] = serde_json::json!(4);
    assert!(LearnedModel::load(MODELS[1].1, &m.to_string()).is_err(), "even median");
}

/// A truncated, corrupted or mismatched model is a clear error at load time, never a panic.
pub fn model_bad_inputs() {
    // Truncated anywhere: an error (cutting inside the data section is caught by the CRC or the
    // extent of a tensor).
    for cut in [0, 4, 8, 100, 1000, WEIGHTS.len() / 2, WEIGHTS.len() - 1] {
        let e = Weights::from_bytes(&WEIGHTS[..cut]).unwrap_err();
        assert!(matches!(e, ModelError::Truncated { .. } | ModelError::Corrupted { .. } | ModelError::Header(_)), "{cut}: {e}");
    }
    assert!(matches!(Weights::from_bytes(&WEIGHTS[..8]).unwrap_err(), ModelError::Truncated { .. }));
    // One flipped bit in the data: the CRC.
    let mut bad = WEIGHTS.to_vec();
    let last = bad.len() - 3;
    bad[last] ^= 0x10;
    let e = Weights::from_bytes(&bad).unwrap_err();
    assert!(matches!(e, ModelError::Corrupted { .. }), "{e}");
    assert!(e.to_string().contains("corrupted"));
    // Not a weight file at all.
    assert!(matches!(Weights::from_bytes(b"\x89PNG\r\n\x1a\n0000000000").unwrap_err(), ModelError::Header(_)));
    assert!(Weights::from_bytes(&[0xff; 64]).is_err());
    // A wrong shape in the header (the data left as is).
    let n = u64::from_le_bytes(WEIGHTS[..8].try_into().unwrap()) as usize;
    let header = std::str::from_utf8(&WEIGHTS[8..8 + n]).unwrap();
    let swapped = header.replace("\"shape\":[72,36,2]", "\"shape\":[36,72,2]");
    assert_ne!(swapped, header);
    let mut file = WEIGHTS[..8].to_vec();
    file.extend_from_slice(swapped.as_bytes());
    file.extend_from_slice(&WEIGHTS[8 + n..]);
    let e = Weights::from_bytes(&file).unwrap_err();
    assert!(matches!(e, ModelError::Shape { name: "conv4.weight", .. }), "{e}");
    // Metadata that is not this model's: another output count, another file size or CRC.
    let meta: serde_json::Value = serde_json::from_str(METADATA).unwrap();
    let with = |path: &[&str], v: serde_json::Value| {
        let mut m = meta.clone();
        let mut p = &mut m;
        for k in &path[..path.len() - 1] {
            p = &mut p[*k];
        }
        p[path[path.len() - 1]] = v;
        m.to_string()
    };
    for (path, v) in [
        (&["architecture", "n_out"][..], serde_json::json!(3)),
        (&["output", "semantics"][..], serde_json::json!("velocity-speed-yaw-frame")),
        (&["weights", "crc32"][..], serde_json::json!("00000000")),
        (&["weights", "bytes"][..], serde_json::json!(1234)),
        (&["window"][..], serde_json::json!(100)),
        (&["channels"][..], serde_json::json!(["acc_x"])),
    ] {
        let e = Network::load(WEIGHTS, Some(&with(path, v))).unwrap_err();
        assert!(matches!(e, ModelError::Metadata(_)), "{path:?}: {e}");
    }
    assert!(matches!(Network::load(WEIGHTS, Some("{")).unwrap_err(), ModelError::Metadata(_)));
    // Bad windows are errors too.
    let net = Network::load(WEIGHTS, None).unwrap();
    assert!(matches!(net.run(&[0.0; 10]).unwrap_err(), ModelError::Input(_)));
    let mut w = vec![0.0f32; 200 * 9];
    w[17] = f32::NAN;
    assert!(matches!(net.run(&w).unwrap_err(), ModelError::Input(_)));
}
