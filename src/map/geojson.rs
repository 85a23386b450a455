//! GeoJSON floor plans.
//!
//! One reader for the layouts a plan comes in:
//! * **ms-indoor** (`geojson_map.json`): feature 0 is the floor's outline, a (Multi)Polygon with
//!   `properties.type = "floor"`; every other feature is a shop or room;
//! * **drawn or exported by a developer**: a FeatureCollection of Polygons and MultiPolygons,
//!   each walkable or an obstacle by its properties: `walkable: true | false`, or a `type`,
//!   `category` or `feature_type` naming walkable ground ([`WALKABLE_KINDS`]: `floor`, `level`,
//!   `walkable`, `walkway`, `corridor`, …, as IMDF's `level` features and `walkway` units do).
//!   Every other polygon blocks, unless its name or kind is in [`ReadSettings::open_names`];
//! * coordinates in longitude/latitude (as GeoJSON's specification has them) or in metres:
//!   [`Coordinates::Auto`] takes longitude/latitude when every coordinate is within ±180 / ±90 and
//!   the plan spans under half a degree.
//!
//! Features that are not polygons (points, lines: labels, IMDF's door `opening`s) are skipped and
//! counted; a ring needs 3 distinct points. Nothing panics on any input: what cannot be read is a
//! [`PlanError`].

use super::{Area, FloorPlan, GeoAnchor, PlanDiagnostics, PlanError, Polygon};
use serde_json::Value;

/// Property values that mark a feature as walkable ground (`type`, `category`, `feature_type`).
pub const WALKABLE_KINDS: &[&str] = &["floor", "level", "walkable", "walkway", "corridor", "hallway", "lobby", "footprint"];

/// How coordinates are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Coordinates {
    /// Longitude/latitude when every coordinate is within ±180 / ±90 and the plan spans under
    /// half a degree; metres otherwise.
    #[default]
    Auto,
    /// Longitude, latitude in degrees (WGS-84).
    LonLat,
    /// x east, y north, metres.
    Metres,
}

/// How a plan is read.
#[derive(Debug, Clone, Default)]
pub struct ReadSettings {
    /// Coordinates: longitude/latitude or metres (default: detected).
    pub coordinates: Coordinates,
    /// Names or kinds of polygons that do not block (rest areas, open rooms). Default: none; on
    /// ms-indoor's site 1 every named polygon blocks (`docs/map.md`).
    pub open_names: Vec<String>,
}

/// Most bytes of GeoJSON text read (64 MiB).
pub const MAX_TEXT_BYTES: usize = 64 << 20;

type Ring = Vec<(f64, f64)>;
/// Polygons as read: each its outer ring and holes.
type Polys = Vec<(Ring, Vec<Ring>)>;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Walkable,
    Obstacle,
    Open,
}

fn ring_of(v: &Value) -> Result<Ring, String> {
    let pts = v.as_array().ok_or("a ring is not an array")?;
    let mut ring = Vec::with_capacity(pts.len());
    for p in pts {
        let c = p.as_array().ok_or("a position is not an array")?;
        let (Some(x), Some(y)) = (c.first().and_then(Value::as_f64), c.get(1).and_then(Value::as_f64)) else {
            return Err("a position has no two numbers".into());
        };
        if ring.last() != Some(&(x, y)) {
            ring.push((x, y));
        }
    }
    if ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
    Ok(ring)
}

/// The polygons of a geometry (Polygon or MultiPolygon); `None` for other geometries.
fn polygons_of(geometry: &Value) -> Option<Result<Polys, String>> {
    let kind = geometry.get("type")?.as_str()?;
    let coords = geometry.get("coordinates")?;
    let polygon = |v: &Value| -> Result<(Ring, Vec<Ring>), String> {
        let rings = v.as_array().ok_or("a polygon is not an array of rings")?;
        let mut it = rings.iter().map(ring_of);
        let outer = it.next().ok_or("a polygon has no ring")??;
        let holes = it.collect::<Result<Vec<_>, _>>()?;
        Ok((outer, holes))
    };
    match kind {
        "Polygon" => Some(polygon(coords).map(|p| vec![p])),
        "MultiPolygon" => Some(coords.as_array().ok_or_else(|| "a MultiPolygon is not an array".to_string()).and_then(|ps| ps.iter().map(polygon).collect())),
        _ => None,
    }
}

fn prop_str<'a>(props: Option<&'a Value>, key: &str) -> Option<&'a str> {
    props?.get(key)?.as_str()
}

/// Whether the feature's properties mark walkable ground: `Some(true)` walkable, `Some(false)`
/// an explicit obstacle, `None` not said (an obstacle, unless open).
fn walkable_mark(props: Option<&Value>) -> Option<bool> {
    if let Some(w) = props.and_then(|p| p.get("walkable")).and_then(Value::as_bool) {
        return Some(w);
    }
    for key in ["type", "category", "feature_type"] {
        if prop_str(props, key).is_some_and(|k| WALKABLE_KINDS.iter().any(|w| w.eq_ignore_ascii_case(k))) {
            return Some(true);
        }
    }
    None
}

/// Reads a GeoJSON FeatureCollection (or one Feature) as a floor plan.
pub fn read(text: &str, settings: &ReadSettings) -> Result<FloorPlan, PlanError> {
    if text.len() > MAX_TEXT_BYTES {
        return Err(PlanError::NotGeoJson(format!("{} bytes, more than {MAX_TEXT_BYTES}", text.len())));
    }
    let root: Value = serde_json::from_str(text).map_err(|e| PlanError::NotGeoJson(e.to_string()))?;
    let features: Vec<&Value> = match root.get("type").and_then(Value::as_str) {
        Some("FeatureCollection") => root.get("features").and_then(Value::as_array).ok_or_else(|| PlanError::NotGeoJson("a FeatureCollection without a features array".into()))?.iter().collect(),
        Some("Feature") => vec![&root],
        _ => return Err(PlanError::NotGeoJson("neither a FeatureCollection nor a Feature".into())),
    };
    let mut diag = PlanDiagnostics::default();
    // (kind, name, polygons) in the file's coordinates.
    let mut read: Vec<(Kind, String, Polys)> = Vec::new();
    for f in features {
        let props = f.get("properties");
        let Some(polys) = f.get("geometry").and_then(polygons_of) else {
            diag.skipped_features += 1;
            continue;
        };
        let polys: Vec<_> = polys.map_err(PlanError::NotGeoJson)?.into_iter().filter(|(o, _)| o.len() >= 3).collect();
        if polys.is_empty() {
            diag.skipped_features += 1;
            continue;
        }
        let name = prop_str(props, "name").unwrap_or("").to_string();
        let open = settings.open_names.iter().any(|n| *n == name || ["type", "category"].iter().any(|k| prop_str(props, k) == Some(n.as_str())));
        let kind = match walkable_mark(props) {
            Some(true) => Kind::Walkable,
            _ if open => Kind::Open,
            _ => Kind::Obstacle,
        };
        match kind {
            Kind::Walkable => diag.walkable_polygons += 1,
            Kind::Open => diag.open_areas += 1,
            Kind::Obstacle => diag.obstacles += 1,
        }
        read.push((kind, name, polys));
    }
    let all = || read.iter().flat_map(|(_, _, ps)| ps.iter().flat_map(|(o, hs)| o.iter().chain(hs.iter().flatten())));
    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    for &(x, y) in all() {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let lonlat = match settings.coordinates {
        Coordinates::LonLat => true,
        Coordinates::Metres => false,
        Coordinates::Auto => lo.0 >= -180.0 && hi.0 <= 180.0 && lo.1 >= -90.0 && hi.1 <= 90.0 && hi.0 - lo.0 < 0.5 && hi.1 - lo.1 < 0.5,
    };
    if lonlat && !(lo.0 >= -180.0 && hi.0 <= 180.0 && lo.1 > -85.0 && hi.1 < 85.0) {
        return Err(PlanError::BadCoordinates(format!("longitude/latitude out of range: {lo:?} to {hi:?}")));
    }
    // The anchor: the walkable area's smallest longitude and latitude.
    let (mut wlo, mut whi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    for &(x, y) in read.iter().filter(|r| r.0 == Kind::Walkable).flat_map(|(_, _, ps)| ps.iter().flat_map(|(o, _)| o.iter())) {
        wlo = (wlo.0.min(x), wlo.1.min(y));
        whi = (whi.0.max(x), whi.1.max(y));
    }
    if !wlo.0.is_finite() {
        return Err(PlanError::NoWalkableArea);
    }
    let anchor = lonlat.then(|| GeoAnchor::new(wlo.0, wlo.1, (wlo.1 + whi.1) / 2.0));
    let to_m = |r: &Ring| -> Ring {
        match anchor {
            Some(a) => r.iter().map(|&(lon, lat)| a.to_m(lon, lat)).collect(),
            None => r.clone(),
        }
    };
    let mut walkable = Vec::new();
    let mut areas = Vec::new();
    for (kind, name, polys) in &read {
        for (o, hs) in polys {
            let polygon = Polygon { outer: to_m(o), holes: hs.iter().map(to_m).collect() };
            match kind {
                Kind::Walkable => walkable.push(polygon),
                _ => areas.push(Area { name: name.clone(), polygon, blocks: *kind == Kind::Obstacle }),
            }
        }
    }
    FloorPlan::new(walkable, areas, anchor, diag)
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLAN_M: &str = r#"{"type":"FeatureCollection","features":[
      {"type":"Feature","properties":{"walkable":true},"geometry":{"type":"Polygon","coordinates":[[[0,0],[30,0],[30,20],[0,20],[0,0]]]}},
      {"type":"Feature","properties":{"name":"shop"},"geometry":{"type":"Polygon","coordinates":[[[5,5],[10,5],[10,10],[5,10],[5,5]]]}},
      {"type":"Feature","properties":{"name":"rest","category":"xiuxiqu"},"geometry":{"type":"Polygon","coordinates":[[[15,5],[20,5],[20,10],[15,10],[15,5]]]}},
      {"type":"Feature","properties":{"name":"label"},"geometry":{"type":"Point","coordinates":[1,1]}}
    ]}"#;

    #[test]
    fn a_plan_in_metres_is_read_with_its_obstacles_and_open_areas() {
        let s = ReadSettings { open_names: vec!["xiuxiqu".into()], ..Default::default() };
        let p = read(PLAN_M, &s).unwrap();
        assert!(p.anchor().is_none());
        assert!(p.is_walkable(2.0, 2.0));
        assert!(!p.is_walkable(7.0, 7.0));
        assert!(p.is_walkable(17.0, 7.0));
        assert!(p.crosses_wall((4.0, 7.0), (6.0, 7.0)));
        assert!(!p.crosses_wall((14.0, 7.0), (16.0, 7.0)));
        let d = p.diagnostics();
        assert_eq!((d.walkable_polygons, d.obstacles, d.open_areas, d.skipped_features), (1, 1, 1, 1));
        assert!(read(PLAN_M, &ReadSettings::default()).unwrap().crosses_wall((14.0, 7.0), (16.0, 7.0)));
    }

    #[test]
    fn lon_lat_round_trips_through_the_anchor() {
        let a = GeoAnchor::new(120.07, 30.29, 30.2908);
        let (x, y) = a.to_m(120.0712, 30.2912);
        let (lon, lat) = a.to_lonlat(x, y);
        assert!((lon - 120.0712).abs() < 1e-10 && (lat - 30.2912).abs() < 1e-10);
        assert!((x - 0.0012f64.to_radians() * 6378137.0 * 30.2908f64.to_radians().cos()).abs() < 1e-6);
    }

    #[test]
    fn bad_plans_are_errors() {
        let s = ReadSettings::default();
        for bad in ["", "nonsense", "[]", "{}", r#"{"type":"FeatureCollection"}"#, r#"{"type":"FeatureCollection","features":[]}"#,
            r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"name":"shop"},"geometry":{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1]]]}}]}"#,
            r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"walkable":true},"geometry":{"type":"Polygon","coordinates":[[[0,0],[1,"x"],[1,1]]]}}]}"#,
            r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"walkable":true},"geometry":{"type":"Polygon","coordinates":[[[0,0],[0,0],[0,0]]]}}]}"#,
            r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"walkable":true},"geometry":{"type":"Polygon","coordinates":[[[0,0],[1e300,0],[0,1e300]]]}}]}"#] {
            assert!(read(bad, &s).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_self_intersecting_outline_is_flagged() {
        let t = r#"{"type":"Feature","properties":{"walkable":true},"geometry":{"type":"Polygon","coordinates":[[[0,0],[10,10],[10,0],[0,10]]]}}"#;
        let p = read(t, &ReadSettings::default()).unwrap();
        assert!(p.diagnostics().degraded());
    }
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod props {
    use super::*;
    use proptest::prelude::*;

    fn coord() -> impl Strategy<Value = String> {
        prop_oneof![
            (-1e6f64..1e6).prop_map(|v| format!("{v}")),
            (-200f64..200.0).prop_map(|v| format!("{v}")),
            Just("1e400".to_string()),
            Just("null".to_string()),
            Just("\"x\"".to_string()),
        ]
    }

    fn ring() -> impl Strategy<Value = String> {
        proptest::collection::vec((coord(), coord()), 0..8).prop_map(|pts| format!("[{}]", pts.iter().map(|(x, y)| format!("[{x},{y}]")).collect::<Vec<_>>().join(",")))
    }

    fn feature() -> impl Strategy<Value = String> {
        let props = prop_oneof![Just(r#"{"walkable":true}"#), Just(r#"{"type":"floor"}"#), Just(r#"{"name":"shop"}"#), Just("null"), Just(r#"{"walkable":"yes"}"#)];
        let kind = prop_oneof![Just("Polygon"), Just("MultiPolygon"), Just("Point"), Just("LineString")];
        (props, kind, proptest::collection::vec(ring(), 0..3)).prop_map(|(p, k, rings)| {
            let rings = format!("[{}]", rings.join(","));
            let coords = if k == "MultiPolygon" { format!("[{rings}]") } else { rings };
            format!(r#"{{"type":"Feature","properties":{p},"geometry":{{"type":"{k}","coordinates":{coords}}}}}"#)
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

        /// Any text: an error or a plan, never a panic.
        #[test]
        fn any_text_is_a_plan_or_an_error(text in ".{0,200}") {
            let _ = read(&text, &ReadSettings::default());
        }

        /// GeoJSON-shaped plans with any coordinates, kinds and properties: a plan whose queries
        /// answer, or an error.
        #[test]
        fn any_feature_collection_is_a_plan_or_an_error(features in proptest::collection::vec(feature(), 0..6), x in -10f64..10.0, y in -10f64..10.0) {
            let text = format!(r#"{{"type":"FeatureCollection","features":[{}]}}"#, features.join(","));
            if let Ok(p) = read(&text, &ReadSettings::default()) {
                let _ = p.is_walkable(x, y);
                let _ = p.crosses_wall((x, y), (y, x));
                let _ = p.nearest_walkable(x, y, 3.0);
                let _ = p.dominant_azimuth_deg();
            }
        }
    }
}
