//! Floor plans: where a walker can be.
//!
//! A [`FloorPlan`] is one floor in local metres, [`crate::NavFrame::Enu`] axes (x east, y north):
//! its walkable area (the outline polygons) minus the polygons that block (shops, rooms, voids),
//! with an index that answers the two questions a map-aided filter asks per particle and step:
//! "does this step cross a wall?" ([`FloorPlan::crosses_wall`]) and "is this point walkable?"
//! ([`FloorPlan::is_walkable`]), each in constant time on average (a uniform grid of edges and a
//! bitmap of the walkable area, built once: [`index`]).
//!
//! Plans are read from GeoJSON ([`geojson`]): the ms-indoor layout (feature 0 the floor's
//! outline, every other feature a room), or a FeatureCollection a developer draws, with each
//! feature marked walkable or obstacle by a property; in longitude/latitude or in metres. A plan
//! in longitude/latitude is anchored once ([`GeoAnchor`]): x east of the walkable area's smallest
//! longitude, y north of its smallest latitude, in Web Mercator metres scaled by the cosine of the
//! area's middle latitude (the ms-indoor waypoints' own frame: its width and height agree with
//! `floor_info.json` to 3 mm on all five floors). [`FloorPlan::to_lonlat`] and
//! [`FloorPlan::from_lonlat`] convert positions both ways (to draw a walk on Leaflet or MapLibre).
//!
//! A plan that cannot be used is an error ([`PlanError`]); one that can be used with care is
//! flagged in [`PlanDiagnostics`] (rings that cross themselves, rooms dropped as unusable).

pub mod axes;
pub mod geojson;
pub mod index;
pub mod synthetic;

use index::{EdgeGrid, Raster};
use serde::Serialize;

/// A polygon: its outer ring and holes, each ring a closed list of (x, y) metres (the last point
/// not repeated).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Polygon {
    /// Outer ring, m.
    pub outer: Vec<(f64, f64)>,
    /// Holes, m.
    pub holes: Vec<Vec<(f64, f64)>>,
}

/// A named area of the plan (a shop, a room, a void).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Area {
    /// The feature's name (empty when it has none).
    pub name: String,
    /// Its polygon, m.
    pub polygon: Polygon,
    /// Whether it blocks walking.
    pub blocks: bool,
}

/// How longitude/latitude maps to the plan's metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GeoAnchor {
    /// Longitude of x = 0, degrees.
    pub lon0_deg: f64,
    /// Latitude of y = 0, degrees.
    pub lat0_deg: f64,
    /// Scale of Web Mercator metres to ground metres: cos(middle latitude).
    pub scale: f64,
}

const EARTH_RADIUS_M: f64 = 6_378_137.0;

fn mercator_y(lat_deg: f64) -> f64 {
    EARTH_RADIUS_M * (std::f64::consts::FRAC_PI_4 + lat_deg.to_radians() / 2.0).tan().ln()
}

impl GeoAnchor {
    /// The anchor at (`lon0_deg`, `lat0_deg`) for an area whose middle latitude is `mid_lat_deg`.
    pub fn new(lon0_deg: f64, lat0_deg: f64, mid_lat_deg: f64) -> Self {
        Self { lon0_deg, lat0_deg, scale: mid_lat_deg.to_radians().cos() }
    }
    /// (x east, y north) metres of (`lon_deg`, `lat_deg`).
    pub fn to_m(&self, lon_deg: f64, lat_deg: f64) -> (f64, f64) {
        let x = EARTH_RADIUS_M * (lon_deg - self.lon0_deg).to_radians() * self.scale;
        let y = (mercator_y(lat_deg) - mercator_y(self.lat0_deg)) * self.scale;
        (x, y)
    }
    /// (longitude, latitude) degrees of (`x_m`, `y_m`).
    pub fn to_lonlat(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let lon = self.lon0_deg + (x_m / self.scale / EARTH_RADIUS_M).to_degrees();
        let my = mercator_y(self.lat0_deg) + y_m / self.scale;
        let lat = (2.0 * (my / EARTH_RADIUS_M).exp().atan() - std::f64::consts::FRAC_PI_2).to_degrees();
        (lon, lat)
    }
}

/// Why a plan cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Not JSON, or not GeoJSON.
    #[error("not a GeoJSON floor plan: {0}")]
    NotGeoJson(String),
    /// No walkable polygon.
    #[error("the plan has no walkable area (no outline or walkable polygon)")]
    NoWalkableArea,
    /// A coordinate is not a finite number, or the plan is larger than [`MAX_EXTENT_M`].
    #[error("bad coordinates: {0}")]
    BadCoordinates(String),
    /// More vertices than [`MAX_VERTICES`].
    #[error("the plan has {0} vertices, more than the {MAX_VERTICES} a plan may have")]
    TooLarge(usize),
}

/// Largest plan, m (either side): a building, not a city.
pub const MAX_EXTENT_M: f64 = 5_000.0;
/// Most vertices a plan may have (bounds the index's memory).
pub const MAX_VERTICES: usize = 2_000_000;

/// What was flagged while reading a plan: usable, but not as drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct PlanDiagnostics {
    /// Features read as walkable outlines.
    pub walkable_polygons: u32,
    /// Features read as obstacles.
    pub obstacles: u32,
    /// Areas read as walkable rooms (not blocking).
    pub open_areas: u32,
    /// Rings that cross themselves (filled even-odd, as drawn; a plan with any is degraded).
    pub self_intersecting_rings: u32,
    /// Features skipped: not polygons, fewer than 3 distinct points, or empty.
    pub skipped_features: u32,
}

impl PlanDiagnostics {
    /// Whether the plan was used other than as drawn.
    pub fn degraded(&self) -> bool {
        self.self_intersecting_rings > 0
    }
}

/// One floor: walkable area, obstacles and the index over their edges.
#[derive(Debug, Clone)]
pub struct FloorPlan {
    walkable: Vec<Polygon>,
    areas: Vec<Area>,
    anchor: Option<GeoAnchor>,
    min_m: (f64, f64),
    max_m: (f64, f64),
    edges: EdgeGrid,
    raster: Raster,
    diagnostics: PlanDiagnostics,
}

impl FloorPlan {
    /// A plan from its walkable polygons and areas (metres); `anchor` when it came from
    /// longitude/latitude.
    pub fn new(walkable: Vec<Polygon>, areas: Vec<Area>, anchor: Option<GeoAnchor>, mut diagnostics: PlanDiagnostics) -> Result<Self, PlanError> {
        if walkable.is_empty() {
            return Err(PlanError::NoWalkableArea);
        }
        let rings = || walkable.iter().chain(areas.iter().filter(|a| a.blocks).map(|a| &a.polygon)).flat_map(|p| std::iter::once(&p.outer).chain(&p.holes));
        let n: usize = rings().map(Vec::len).sum();
        if n > MAX_VERTICES {
            return Err(PlanError::TooLarge(n));
        }
        let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
        for &(x, y) in walkable.iter().flat_map(|p| &p.outer) {
            if !(x.is_finite() && y.is_finite()) {
                return Err(PlanError::BadCoordinates(format!("({x}, {y})")));
            }
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        for &(x, y) in rings().flatten() {
            if !(x.is_finite() && y.is_finite()) {
                return Err(PlanError::BadCoordinates(format!("({x}, {y})")));
            }
        }
        if !(hi.0 > lo.0 && hi.1 > lo.1) {
            return Err(PlanError::NoWalkableArea);
        }
        if hi.0 - lo.0 > MAX_EXTENT_M || hi.1 - lo.1 > MAX_EXTENT_M {
            return Err(PlanError::BadCoordinates(format!("the walkable area is {:.0} × {:.0} m, more than {MAX_EXTENT_M} m", hi.0 - lo.0, hi.1 - lo.1)));
        }
        diagnostics.self_intersecting_rings = rings().filter(|r| index::self_intersects(r)).count() as u32;
        let blocking: Vec<&Polygon> = areas.iter().filter(|a| a.blocks).map(|a| &a.polygon).collect();
        let edges = EdgeGrid::build(rings(), lo, hi);
        let raster = Raster::build(&walkable, &blocking, lo, hi);
        Ok(Self { walkable, areas, anchor, min_m: lo, max_m: hi, edges, raster, diagnostics })
    }

    /// Reads a GeoJSON plan ([`geojson::read`]).
    pub fn from_geojson(text: &str, settings: &geojson::ReadSettings) -> Result<Self, PlanError> {
        geojson::read(text, settings)
    }

    /// Whether (`x_m`, `y_m`) is walkable (inside the outline, outside every obstacle), to the
    /// bitmap's resolution ([`Self::resolution_m`]).
    pub fn is_walkable(&self, x_m: f64, y_m: f64) -> bool {
        self.raster.get(x_m, y_m)
    }

    /// Whether the straight step from `a` to `b` (m) crosses an edge of the outline or of an
    /// obstacle.
    pub fn crosses_wall(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        self.edges.crosses(a, b)
    }

    /// The walkable point nearest (`x_m`, `y_m`) within `max_m` (to the bitmap's resolution), or
    /// `None`. Cost O((max_m / resolution)²) at worst.
    pub fn nearest_walkable(&self, x_m: f64, y_m: f64, max_m: f64) -> Option<(f64, f64)> {
        self.raster.nearest(x_m, y_m, max_m)
    }

    /// The bitmap's cell size, m.
    pub fn resolution_m(&self) -> f64 {
        self.raster.cell_m()
    }

    /// Share of the bounding box that is walkable, in [0, 1].
    pub fn walkable_share(&self) -> f64 {
        self.raster.share()
    }

    /// Smallest (x, y) of the walkable area, m.
    pub fn min_m(&self) -> (f64, f64) {
        self.min_m
    }

    /// Largest (x, y) of the walkable area, m.
    pub fn max_m(&self) -> (f64, f64) {
        self.max_m
    }

    /// The walkable polygons (outlines), m.
    pub fn walkable(&self) -> &[Polygon] {
        &self.walkable
    }

    /// The named areas (obstacles and open rooms), m.
    pub fn areas(&self) -> &[Area] {
        &self.areas
    }

    /// The longitude/latitude anchor, when the plan was read in longitude/latitude.
    pub fn anchor(&self) -> Option<GeoAnchor> {
        self.anchor
    }

    /// (longitude, latitude) of a plan position, when the plan has an anchor.
    pub fn to_lonlat(&self, x_m: f64, y_m: f64) -> Option<(f64, f64)> {
        self.anchor.map(|a| a.to_lonlat(x_m, y_m))
    }

    /// Plan metres of a (longitude, latitude), when the plan has an anchor.
    pub fn from_lonlat(&self, lon_deg: f64, lat_deg: f64) -> Option<(f64, f64)> {
        self.anchor.map(|a| a.to_m(lon_deg, lat_deg))
    }

    /// A landmark's position in plan metres: floor-plan coordinates as they are, WGS-84 ones
    /// through the anchor (`None` for a plan drawn in metres).
    pub fn position_of(&self, p: &crate::sample::LandmarkPosition) -> Option<(f64, f64)> {
        match *p {
            crate::sample::LandmarkPosition::PlanM { x_m, y_m } => Some((x_m, y_m)),
            crate::sample::LandmarkPosition::Wgs84 { lat_deg, lon_deg } => self.from_lonlat(lon_deg, lat_deg),
        }
    }

    /// The magnetic declination at the plan's centre, degrees east of true north, at the decimal
    /// `year` (the World Magnetic Model, [`crate::wmm`]); `None` for a plan in metres (no place)
    /// or a year the model does not cover (2025.0-2030.0).
    pub fn declination_deg(&self, year: f64) -> Option<f64> {
        let (lon, lat) = self.to_lonlat(0.5 * (self.min_m.0 + self.max_m.0), 0.5 * (self.min_m.1 + self.max_m.1))?;
        crate::wmm::declination_deg(lat, lon, 0.0, year)
    }

    /// What was flagged while reading.
    pub fn diagnostics(&self) -> PlanDiagnostics {
        self.diagnostics
    }

    /// The plan's dominant wall direction: the azimuth (degrees clockwise from the plan's north,
    /// in [0, 90)) that the most wall length runs along or across, modulo 90°; `None` for a plan
    /// without walls or with no direction standing out (a round plan). Length-weighted
    /// histogram of every outline and obstacle edge, 1° bins, smoothed over ±3°.
    pub fn dominant_azimuth_deg(&self) -> Option<f64> {
        let mut bins = [0.0f64; 90];
        for r in self.blocking_rings() {
            for i in 0..r.len() {
                let (a, b) = (r[i], r[(i + 1) % r.len()]);
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                axes::add_edge(&mut bins, (dx, dy), dx.hypot(dy));
            }
        }
        axes::peak_azimuth_deg(&bins)
    }

    /// Every ring whose edges are walls: the walkable outlines' and the blocking areas'.
    pub(crate) fn blocking_rings(&self) -> impl Iterator<Item = &Vec<(f64, f64)>> {
        self.walkable.iter().chain(self.areas.iter().filter(|a| a.blocks).map(|a| &a.polygon)).flat_map(|p| std::iter::once(&p.outer).chain(&p.holes))
    }

    /// Edges in the index (outline and obstacle edges).
    pub fn edge_count(&self) -> usize {
        self.edges.edge_count()
    }

    /// Heap memory of the index, bytes.
    pub fn index_bytes(&self) -> usize {
        self.edges.bytes() + self.raster.bytes()
    }

    /// The same plan moved by (`dx_m`, `dy_m`) (a plan drawn off by metres, for tests of
    /// robustness).
    pub fn shifted(&self, dx_m: f64, dy_m: f64) -> Result<Self, PlanError> {
        let mv = |p: &Polygon| Polygon {
            outer: p.outer.iter().map(|&(x, y)| (x + dx_m, y + dy_m)).collect(),
            holes: p.holes.iter().map(|h| h.iter().map(|&(x, y)| (x + dx_m, y + dy_m)).collect()).collect(),
        };
        let walkable = self.walkable.iter().map(mv).collect();
        let areas = self.areas.iter().map(|a| Area { polygon: mv(&a.polygon), ..a.clone() }).collect();
        Self::new(walkable, areas, self.anchor, self.diagnostics)
    }
}
