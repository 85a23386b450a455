//! Floor plans on real data (`../shared/data/ms-indoor/site1/<floor>/`, never copied into the
//! repository): the reader against `floor_info.json` and the waypoints, the map-aided method
//! against the map-free default on walks of a report floor (the mall's split: B1 tunes, F1-F4
//! report; `docs/map.md`).
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::{evaluate_recording_on_plan, Method, Scoring};
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::map::FloorPlan;
use inertial_nav::nav::map_aided::{MapMotion, MapSettings};
use inertial_nav::nav::{FusedSettings, NavSettings};
use inertial_nav::sample::LandmarkPosition;
use std::sync::Arc;

fn plan(d: &std::path::Path, floor: &str) -> FloorPlan {
    let text = std::fs::read_to_string(d.join("ms-indoor/site1").join(floor).join("geojson_map.json")).unwrap();
    FloorPlan::from_geojson(&text, &Default::default()).unwrap()
}

fn walks(d: &std::path::Path, floor: &str) -> Vec<std::path::PathBuf> {
    shared::mall_walks(d, &[floor])
}

/// Every floor's plan spans what its `floor_info.json` says (the waypoints' frame), and the
/// waypoints stand on its walkable ground (the data README: 98.3-100 % in the corridors).
#[test]
fn the_plans_are_in_the_waypoints_frame_and_the_waypoints_are_walkable() {
    let Some(d) = shared::shared_data() else { return };
    for floor in ["B1", "F1", "F2", "F3", "F4"] {
        let p = plan(&d, floor);
        let info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("ms-indoor/site1").join(floor).join("floor_info.json")).unwrap()).unwrap();
        let (w, h) = (info["map_info"]["width"].as_f64().unwrap(), info["map_info"]["height"].as_f64().unwrap());
        let (lo, hi) = (p.min_m(), p.max_m());
        assert!(lo.0.abs() < 1e-9 && lo.1.abs() < 1e-9, "{floor}: {lo:?}");
        assert!((hi.0 - w).abs() < 0.01 && (hi.1 - h).abs() < 0.01, "{floor}: {hi:?} against {w} × {h}");
        assert!(p.anchor().is_some() && !p.diagnostics().degraded(), "{floor}");
        let (mut n, mut on) = (0, 0);
        for f in walks(&d, floor).iter().step_by(4) {
            let rec = read_log(&std::fs::read(f).unwrap(), &ReaderSettings::default()).unwrap();
            for l in rec.landmarks() {
                if let LandmarkPosition::PlanM { x_m, y_m } = l.position {
                    n += 1;
                    // Within one bitmap cell of walkable ground (a waypoint on a shop's edge).
                    on += usize::from(p.nearest_walkable(x_m, y_m, p.resolution_m()).is_some());
                }
            }
        }
        assert!(n > 50 && on as f64 >= 0.97 * n as f64, "{floor}: {on} of {n} waypoints walkable");
        // The round trip through longitude/latitude.
        let (lon, lat) = p.to_lonlat(100.0, 50.0).unwrap();
        let (x, y) = p.from_lonlat(lon, lat).unwrap();
        assert!((x - 100.0).abs() < 1e-6 && (y - 50.0).abs() < 1e-6);
    }
}

/// On walks of a report floor (F1, every fourth of its 106, start-position with the World
/// Magnetic Model's declination), the map-aided default (`map-gyro`, chosen on B1) and the same
/// filter on the fused filter's steps (`map-fused`, the default before it) show a smaller live
/// p75 than the map-free default, and nothing is NaN.
#[test]
fn the_map_aided_method_beats_the_map_free_default_on_a_report_floor() {
    let Some(d) = shared::shared_data() else { return };
    let p = Arc::new(plan(&d, "F1"));
    let model = Arc::new(inertial_nav::model::learned_model::LearnedModel::load(
        &std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/models/dl-velocity.safetensors")).unwrap(),
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/dl-velocity.json")).unwrap(),
    ).unwrap());
    let declination_rad = (-5.6f64).to_radians();
    let methods = [
        Method { name: "fused-dl", settings: NavSettings::Fused(FusedSettings::default()), model: Some(model.clone()) },
        Method { name: "map-fused", settings: NavSettings::Map(MapSettings { motion: MapMotion::Fused(FusedSettings::default()), declination_deg: -5.6, ..MapSettings::default() }), model: None },
        // The default with a plan: the steps on the gyroscope's heading.
        Method { name: "map-gyro", settings: NavSettings::Map(MapSettings { declination_deg: -5.6, ..MapSettings::default() }), model: None },
    ];
    let (mut free, mut map, mut gyro) = (Vec::new(), Vec::new(), Vec::new());
    for f in walks(&d, "F1").iter().step_by(4) {
        let rec = read_log(&std::fs::read(f).unwrap(), &ReaderSettings::default()).unwrap();
        let out = evaluate_recording_on_plan(&rec, &methods, Protocol::StartPosition { declination_rad }, Scoring::Live, Some(&p)).unwrap();
        free.extend(out[0].landmarks.errors.iter().map(|e| e.error_m));
        map.extend(out[1].landmarks.errors.iter().map(|e| e.error_m));
        gyro.extend(out[2].landmarks.errors.iter().map(|e| e.error_m));
    }
    let p75 = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[(0.75 * (v.len() - 1) as f64).round() as usize]
    };
    assert!(map.iter().chain(&gyro).all(|e| e.is_finite()));
    let (f75, m75, g75) = (p75(&mut free), p75(&mut map), p75(&mut gyro));
    eprintln!("F1 every 4th walk, live p75: fused-dl {f75:.2}, map-fused {m75:.2}, map-gyro {g75:.2} m");
    // Measured: map-fused 3.97 and map-gyro 3.64 against fused-dl 5.68 m here; on all 414
    // walks of F1-F4, 3.97 and 3.65 against 6.42 m (docs/map.md).
    assert!(m75 < 0.9 * f75, "map-fused live p75 {m75:.2} m against fused-dl {f75:.2} m");
    assert!(g75 < 0.9 * f75, "map-gyro live p75 {g75:.2} m against fused-dl {f75:.2} m");
}

/// `map-gyro-dl` (docs/map.md, "The learned speed under the plan", "The pendulum beside the
/// learned speed") on a floor its models never saw: better than `map-gyro` with a model that has
/// seen the building (`both-b3`: IPIN and B1) and with one that has not (`lobo-mall`: the IPIN
/// museum alone).
#[test]
fn the_learned_speed_on_the_plan_helps_with_a_model_of_the_building_and_with_one_of_another() {
    let Some(d) = shared::shared_data() else { return };
    let p = Arc::new(plan(&d, "F1"));
    let load = |rel: &str| {
        let base = format!("{}/models/folds/{rel}", env!("CARGO_MANIFEST_DIR"));
        Arc::new(inertial_nav::model::learned_model::LearnedModel::load(&std::fs::read(format!("{base}.safetensors")).unwrap(), &std::fs::read_to_string(format!("{base}.json")).unwrap()).unwrap())
    };
    let declination_rad = (-5.6f64).to_radians();
    let speed = NavSettings::Map(MapSettings { declination_deg: -5.6, ..MapSettings::gyro_speed() });
    let methods = [
        Method { name: "map-gyro", settings: NavSettings::Map(MapSettings { declination_deg: -5.6, ..MapSettings::default() }), model: None },
        Method { name: "map-gyro-dl", settings: speed, model: Some(load("both-warp-seed1/both-b3-velocity-speed")) },
        Method { name: "map-gyro-dl-museum", settings: speed, model: Some(load("speed-warp-seed1/lobo-mall-velocity-speed")) },
    ];
    let mut errs = [Vec::new(), Vec::new(), Vec::new()];
    let mut weight = [0.0, 0.0];
    for f in walks(&d, "F1") {
        let rec = read_log(&std::fs::read(f).unwrap(), &ReaderSettings::default()).unwrap();
        let out = evaluate_recording_on_plan(&rec, &methods, Protocol::StartPosition { declination_rad }, Scoring::Live, Some(&p)).unwrap();
        for (e, o) in errs.iter_mut().zip(&out) {
            e.extend(o.landmarks.errors.iter().map(|e| e.error_m));
        }
        for (w, o) in weight.iter_mut().zip(&out[1..]) {
            *w += o.map.map_or(0.0, |m| m.speed_weight);
        }
    }
    let p75 = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[(0.75 * (v.len() - 1) as f64).round() as usize]
    };
    assert!(errs.iter().flatten().all(|e| e.is_finite()));
    let [g, b, m] = &mut errs;
    let (g75, b75, m75) = (p75(g), p75(b), p75(m));
    eprintln!("F1, live p75: map-gyro {g75:.2}, map-gyro-dl (both-b3) {b75:.2}, (museum) {m75:.2} m; speed weight summed {weight:?}");
    // Measured: 3.78, 3.10 and 3.13 m (0.82× and 0.83×; before the plan's axes 4.05, 3.43 and
    // 3.37 m; before each step took half the model's walking direction off the phone's axis,
    // 4.05, 3.48 and 3.54 m; with the fixed step beside the speed, before the pendulum, 3.81 and
    // 4.14 m against 4.06); on F1-F4 (four filter seeds, three folds and three museum models)
    // 3.61, 2.91 and 3.08 m.
    assert!(b75 < 0.89 * g75, "map-gyro-dl (both-b3) live p75 {b75:.2} m against map-gyro {g75:.2} m");
    assert!(m75 < 0.88 * g75, "map-gyro-dl (museum) live p75 {m75:.2} m against map-gyro {g75:.2} m");
}

/// A plan drawn 3 m off (one floor plan of the competition's larger set was known to be shifted
/// by a few metres): the method still runs on every walk, finite, worse but not lost.
#[test]
fn a_plan_shifted_by_metres_degrades_without_breaking() {
    let Some(d) = shared::shared_data() else { return };
    let good = Arc::new(plan(&d, "F1"));
    let shifted = Arc::new(good.shifted(3.0, 0.0).unwrap());
    let methods = [Method { name: "map-gyro", settings: NavSettings::Map(MapSettings { declination_deg: -5.6, ..MapSettings::default() }), model: None }];
    let declination_rad = (-5.6f64).to_radians();
    let mut p75s = Vec::new();
    for p in [&good, &shifted] {
        let mut errs = Vec::new();
        for f in walks(&d, "F1").iter().step_by(8) {
            let rec = read_log(&std::fs::read(f).unwrap(), &ReaderSettings::default()).unwrap();
            let out = evaluate_recording_on_plan(&rec, &methods, Protocol::StartPosition { declination_rad }, Scoring::Live, Some(p)).unwrap();
            assert!(out[0].map.is_some_and(|m| m.started && m.weight_resets == 0), "{f:?}");
            errs.extend(out[0].landmarks.errors.iter().map(|e| e.error_m));
        }
        assert!(errs.iter().all(|e| e.is_finite()));
        errs.sort_by(f64::total_cmp);
        p75s.push(errs[(0.75 * (errs.len() - 1) as f64).round() as usize]);
    }
    eprintln!("live p75 on the plan as drawn {:.2} m, shifted 3 m {:.2} m", p75s[0], p75s[1]);
    assert!(p75s[1] < 3.0 * p75s[0] + 3.0, "{p75s:?}");
}

/// The declination a plan's place gives (the World Magnetic Model at F1's centre, 30.293° N,
/// 120.075° E): `pygeomag`'s −6.0547° at 2026.0 (`scripts/wmm_reference.py`), and the data
/// README's −5.6° for the recordings' year 2019 (an older model; WMM2025 refuses 2019).
#[test]
fn a_plans_place_gives_its_declination() {
    let Some(d) = shared::shared_data() else { return };
    let p = plan(&d, "F1");
    let dec = p.declination_deg(2026.0).unwrap();
    assert!((dec - -6.0547).abs() < 0.01, "{dec}");
    assert!(p.declination_deg(2019.9).is_none(), "before the model's epoch");
    let metres = FloorPlan::from_geojson(r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"walkable":true},"geometry":{"type":"Polygon","coordinates":[[[0,0],[50,0],[50,50],[0,0]]]}}]}"#, &inertial_nav::map::geojson::ReadSettings { coordinates: inertial_nav::map::geojson::Coordinates::Metres, ..Default::default() }).unwrap();
    assert!(metres.declination_deg(2026.0).is_none(), "a plan in metres has no place");
}

/// `inav eval --open-names`: a B1 walk (the tuning floor) that starts inside a shop's polygon
/// (`youjuanshaobing`, which the mall's walks cross, docs/map.md "Which walks the error comes
/// from") is put 2.6 m off its start on the corridor while the shop blocks, and on its start
/// with the shop open; its live errors then drop (measured 7.9-16.2 m → 0.9-3.9 m).
#[test]
fn open_names_make_a_plan_polygon_walkable_in_the_cli() {
    let Some(d) = shared::shared_data() else { return };
    let walk = d.join("ms-indoor/site1/B1/5dda333f9191710006b5732e.txt.gz");
    let run = |open: &[&str]| {
        let w = walk.to_str().unwrap();
        let mut args = vec!["eval", w, "--map", "auto", "--protocol", "start-position", "--declination", "-5.6", "--live", "--only", "map-fused", "--json"];
        args.extend_from_slice(open);
        let (code, out, err) = shared::inav(&args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let t = &v["trials"][0];
        let errs: Vec<f64> = t["errors_m"]["map-fused"].as_array().unwrap().iter().map(|e| e.as_f64().unwrap()).collect();
        (t["map"]["map-fused"]["start_snapped_m"].as_f64().unwrap(), errs.iter().cloned().fold(0.0, f64::max))
    };
    let (snapped, worst) = run(&[]);
    let (snapped_open, worst_open) = run(&["--open-names", "youjuanshaobing"]);
    assert!(snapped > 2.0 && snapped_open == 0.0, "start moved {snapped:.2} m blocked, {snapped_open:.2} m open");
    assert!(worst_open < 0.5 * worst, "worst live error {worst:.2} m blocked, {worst_open:.2} m open");
    // Without a plan the names have nothing to open: refused, as --particles is.
    for cmd in ["eval", "replay"] {
        let (code, _, err) = shared::inav(&[cmd, walk.to_str().unwrap(), "--open-names", "youjuanshaobing"]);
        assert_eq!(code, 1, "{cmd}: {err}");
        assert!(err.contains("apply with --map") && !err.contains("panicked"), "{cmd}: {err}");
    }
}

/// `inav eval --map … --stride MODEL`: the map-aided method on the gyroscope with that step
/// length (`map-gyro-<model>`, docs/map.md "The step length under the plan"), scored beside
/// `map-gyro` on the same steps with other lengths.
#[test]
fn map_gyro_takes_a_stride_model_in_the_cli() {
    let Some(d) = shared::shared_data() else { return };
    let walk = d.join("ms-indoor/site1/B1/5dda14979191710006b5720e.txt.gz");
    let w = walk.to_str().unwrap();
    let (code, out, err) = shared::inav(&["eval", w, "--map", "auto", "--protocol", "start-position", "--declination", "-5.6", "--stride", "weinberg", "--only", "map-gyro,map-gyro-weinberg", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // With a plan the default is the map-aided method, as `inav replay --map` and the page run.
    assert_eq!(v["default_method"], inertial_nav::nav::DEFAULT_METHOD_ON_PLAN);
    let t = &v["trials"][0];
    let steps = |m: &str| t["map"][m]["steps"].as_u64().unwrap();
    let scale = |m: &str| t["map"][m]["scale"].as_f64().unwrap();
    assert!(steps("map-gyro") > 10 && steps("map-gyro") == steps("map-gyro-weinberg"), "{t}");
    let n = |m: &str| t["errors_m"][m].as_array().unwrap().len();
    assert_eq!(n("map-gyro"), n("map-gyro-weinberg"));
    // Another step length: the walk's lengths differ (the cloud's scale or the motion model's).
    let (a, b) = (v["methods"]["map-gyro"]["distance"]["p50_ratio"].as_f64().unwrap(), v["methods"]["map-gyro-weinberg"]["distance"]["p50_ratio"].as_f64().unwrap());
    assert!((a - b).abs() > 1e-3 || (scale("map-gyro") - scale("map-gyro-weinberg")).abs() > 1e-3, "{a} {b}");
}

#[test]
fn map_gyro_takes_a_model_s_speed_in_the_cli() {
    // `map-gyro-dl` (docs/map.md, "The learned speed under the plan"): the same steps as
    // `map-gyro`, their lengths from a model that never saw B1; a model of another kind refused.
    let Some(d) = shared::shared_data() else { return };
    let walk = d.join("ms-indoor/site1/B1/5dda14979191710006b5720e.txt.gz");
    let w = walk.to_str().unwrap();
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/models/folds/lobo-warp-seed1/lobo-ipin-velocity-speed.json");
    let (code, out, err) = shared::inav(&["eval", w, "--map", "auto", "--protocol", "start-position", "--declination", "-5.6", "--map-model", model, "--only", "map-gyro,map-gyro-dl", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let t = &v["trials"][0];
    let steps = |m: &str| t["map"][m]["steps"].as_u64().unwrap();
    assert!(steps("map-gyro") > 10 && steps("map-gyro") == steps("map-gyro-dl"), "{t}");
    let errs = |m: &str| t["errors_m"][m].as_array().unwrap().iter().map(|e| e.as_f64().unwrap()).collect::<Vec<_>>();
    assert_eq!(errs("map-gyro").len(), errs("map-gyro-dl").len());
    assert_ne!(errs("map-gyro"), errs("map-gyro-dl"));
    assert!(errs("map-gyro-dl").iter().all(|e| e.is_finite() && *e < 20.0), "{:?}", errs("map-gyro-dl"));
    // `--stride fixed`: the same mixture beside the fixed 0.7 m step (`map-gyro-dl-fixed`), not
    // the pendulum's, which `map-gyro-dl` takes: the same steps, other lengths.
    let (code, out, err) = shared::inav(&["eval", w, "--map", "auto", "--protocol", "start-position", "--declination", "-5.6", "--map-model", model, "--stride", "fixed", "--only", "map-gyro-dl,map-gyro-dl-fixed", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let t = &v["trials"][0];
    assert_eq!(t["map"]["map-gyro-dl"]["steps"], t["map"]["map-gyro-dl-fixed"]["steps"]);
    let ratio = |m: &str| v["methods"][m]["distance"]["p50_ratio"].as_f64().unwrap();
    assert!((ratio("map-gyro-dl") - ratio("map-gyro-dl-fixed")).abs() > 1e-3, "{} {}", ratio("map-gyro-dl"), ratio("map-gyro-dl-fixed"));
    // `--step-length` names that fixed step for `map-gyro-dl` too (as `inav replay` and the page
    // take it); the `--stride` methods keep their models.
    let (code, out, err) = shared::inav(&["eval", w, "--map", "auto", "--protocol", "start-position", "--declination", "-5.6", "--map-model", model, "--stride", "fixed,pendulum", "--step-length", "0.7", "--only", "map-gyro-dl,map-gyro-dl-fixed,map-gyro-dl-pendulum", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v2: serde_json::Value = serde_json::from_str(&out).unwrap();
    let e2 = |m: &str| v2["trials"][0]["errors_m"][m].clone();
    assert_eq!(e2("map-gyro-dl"), e2("map-gyro-dl-fixed"));
    assert_eq!(e2("map-gyro-dl-pendulum"), t["errors_m"]["map-gyro-dl"], "the pendulum method kept its model");
    let heading = concat!(env!("CARGO_MANIFEST_DIR"), "/models/dl-heading.json");
    let (code, _, err) = shared::inav(&["eval", w, "--map", "auto", "--map-model", heading, "--only", "map-gyro"]);
    assert_ne!(code, 0);
    assert!(err.contains("not dl-velocity"), "{err}");
    // `inav replay --map --model`: the same method on one walk, the walls' weight on the speed
    // printed; without the model, `map-gyro`, elsewhere; a dl-heading model refused.
    let (code, with, err) = shared::inav(&["replay", w, "--map", "auto", "--declination", "-5.6", "--model", model]);
    assert_eq!(code, 0, "{err}");
    assert!(with.contains("weight on the learned speed"), "{with}");
    let (code, without, err) = shared::inav(&["replay", w, "--map", "auto", "--declination", "-5.6"]);
    assert_eq!(code, 0, "{err}");
    let last = |o: &str| o.lines().find(|l| l.starts_with("final")).unwrap_or_default().to_string();
    assert_ne!(last(&with), last(&without));
    let (code, _, err) = shared::inav(&["replay", w, "--map", "auto", "--model", heading]);
    assert_ne!(code, 0);
    assert!(err.contains("dl-velocity --model"), "{err}");
}
