//! [`FloorPlan`]: a floor plan read from GeoJSON in JavaScript, for a map-aided `Navigator`
//! (`Navigator.withPlan`), a replay on the plan (`replayLog(…, plan)`) and the renderer
//! (`Renderer.setPlan`). The reading, the frame and the index are the core's [`crate::map`].

use super::{options_json, to_js};
use crate::map::geojson::{Coordinates, ReadSettings};
use std::sync::Arc;
use wasm_bindgen::prelude::*;

/// One floor's plan: walkable area, obstacles and the index the map-aided method queries.
/// Positions are metres in the plan's frame (x east, y north; for a plan in longitude/latitude,
/// east of its smallest longitude and north of its smallest latitude: `toLonLat`/`fromLonLat`).
/// Shared, not copied, by the navigators and replays given it.
#[wasm_bindgen(js_name = FloorPlan)]
pub struct JsFloorPlan {
    pub(crate) plan: Arc<crate::map::FloorPlan>,
}

/// `FloorPlan.fromGeoJson` options.
#[derive(serde::Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct PlanOptions {
    coordinates: Option<CoordinatesName>,
    open_names: Option<Vec<String>>,
}

#[derive(serde::Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum CoordinatesName {
    Auto,
    Lonlat,
    Metres,
}

#[derive(serde::Serialize)]
struct PlanInfo {
    #[serde(flatten)]
    read: crate::map::PlanDiagnostics,
    degraded: bool,
    anchored: bool,
    min_x_m: f64,
    min_y_m: f64,
    max_x_m: f64,
    max_y_m: f64,
    walkable_share: f64,
    resolution_m: f64,
    edges: usize,
    index_bytes: usize,
}

#[wasm_bindgen(js_class = FloorPlan)]
impl JsFloorPlan {
    /// Reads a plan from GeoJSON text: the ms-indoor layout (feature 0 the outline, the others
    /// rooms) or a FeatureCollection whose polygons are marked walkable (`walkable: true`, or a
    /// `type` / `category` / `feature_type` such as "floor", "corridor", "walkway") or obstacles
    /// (every other polygon), in longitude/latitude or metres. `options`: `{ coordinates:
    /// "auto" | "lonlat" | "metres" (default "auto"), open_names: [names of polygons that do not
    /// block] }`. Throws on what cannot be used (not GeoJSON, no walkable area, bad coordinates,
    /// too large); a plan usable with care (self-intersecting rings) is read and flagged in
    /// `diagnostics().degraded`.
    #[wasm_bindgen(js_name = fromGeoJson)]
    pub fn from_geojson(text: &str, #[wasm_bindgen(unchecked_optional_param_type = "PlanOptions")] options: Option<JsValue>) -> Result<JsFloorPlan, JsError> {
        let json = options_json(&options.unwrap_or(JsValue::UNDEFINED))?;
        let o: PlanOptions = if json.is_null() { PlanOptions::default() } else { serde_json::from_value(json).map_err(|e| JsError::new(&format!("plan options: {e}")))? };
        let settings = ReadSettings {
            coordinates: match o.coordinates.unwrap_or(CoordinatesName::Auto) {
                CoordinatesName::Auto => Coordinates::Auto,
                CoordinatesName::Lonlat => Coordinates::LonLat,
                CoordinatesName::Metres => Coordinates::Metres,
            },
            open_names: o.open_names.unwrap_or_default(),
        };
        let plan = crate::map::FloorPlan::from_geojson(text, &settings).map_err(|e| JsError::new(&format!("plan: {e}")))?;
        Ok(JsFloorPlan { plan: Arc::new(plan) })
    }

    /// The plan the demo's synthetic walk (`replaySynthetic`) is walked on: corridors 3 m wide
    /// along its true path, rooms elsewhere, in longitude/latitude (as its landmarks).
    pub fn synthetic() -> JsFloorPlan {
        let text = crate::synthetic::default_walk_plan_geojson();
        let plan = crate::map::FloorPlan::from_geojson(&text, &ReadSettings::default()).expect("the synthetic plan reads");
        JsFloorPlan { plan: Arc::new(plan) }
    }

    /// What was read and the index: `{ walkable_polygons, obstacles, open_areas,
    /// self_intersecting_rings, skipped_features, degraded, anchored, min_x_m, min_y_m, max_x_m,
    /// max_y_m, walkable_share, resolution_m, edges, index_bytes }`.
    #[wasm_bindgen(unchecked_return_type = "PlanDiagnostics")]
    pub fn diagnostics(&self) -> JsValue {
        let p = &self.plan;
        let (min, max) = (p.min_m(), p.max_m());
        to_js(&PlanInfo {
            read: p.diagnostics(),
            degraded: p.diagnostics().degraded(),
            anchored: p.anchor().is_some(),
            min_x_m: min.0,
            min_y_m: min.1,
            max_x_m: max.0,
            max_y_m: max.1,
            walkable_share: p.walkable_share(),
            resolution_m: p.resolution_m(),
            edges: p.edge_count(),
            index_bytes: p.index_bytes(),
        })
    }

    /// Whether (x, y) m is walkable ground (false for anything not finite).
    #[wasm_bindgen(js_name = isWalkable)]
    pub fn is_walkable(&self, x_m: f64, y_m: f64) -> bool {
        self.plan.is_walkable(x_m, y_m)
    }

    /// The walkable point nearest (x, y) m within `max_m` m, as `[x, y]`; empty when there is none.
    #[wasm_bindgen(js_name = nearestWalkable)]
    pub fn nearest_walkable(&self, x_m: f64, y_m: f64, max_m: f64) -> Vec<f64> {
        self.plan.nearest_walkable(x_m, y_m, max_m).map_or_else(Vec::new, |(x, y)| vec![x, y])
    }

    /// The plan's (x, y) m as `[longitude, latitude]` degrees; empty for a plan in metres.
    #[wasm_bindgen(js_name = toLonLat)]
    pub fn to_lonlat(&self, x_m: f64, y_m: f64) -> Vec<f64> {
        self.plan.to_lonlat(x_m, y_m).filter(|p| p.0.is_finite() && p.1.is_finite()).map_or_else(Vec::new, |(lon, lat)| vec![lon, lat])
    }

    /// Longitude, latitude (degrees) as the plan's `[x, y]` m; empty for a plan in metres.
    #[wasm_bindgen(js_name = fromLonLat)]
    pub fn from_lonlat(&self, lon_deg: f64, lat_deg: f64) -> Vec<f64> {
        self.plan.from_lonlat(lon_deg, lat_deg).filter(|p| p.0.is_finite() && p.1.is_finite()).map_or_else(Vec::new, |(x, y)| vec![x, y])
    }

    /// The magnetic declination at the plan's centre, degrees east of true north (the World
    /// Magnetic Model 2025), at `decimal_year` (default: now); `undefined` for a plan in metres or
    /// a year outside 2025.0-2030.0. What `Navigator.withPlan` uses when its options give no
    /// `declination_deg`.
    #[wasm_bindgen(js_name = declinationDeg)]
    pub fn declination_deg(&self, decimal_year: Option<f64>) -> Option<f64> {
        self.plan.declination_deg(decimal_year.unwrap_or_else(|| crate::wmm::decimal_year(js_sys::Date::now())))
    }

    /// The building's dominant wall direction, degrees clockwise from north in [0, 90), or
    /// `undefined` when the plan has none (for the fused method's `building_axis_deg`).
    #[wasm_bindgen(js_name = dominantAzimuthDeg)]
    pub fn dominant_azimuth_deg(&self) -> Option<f64> {
        self.plan.dominant_azimuth_deg()
    }
}
