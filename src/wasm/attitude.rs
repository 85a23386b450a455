//! [`AttitudeFilter`]: the Madgwick filter on its own, one update per call, for callers that
//! want the attitude alone (and for the benchmark against the `ahrs` npm package).

use crate::attitude::madgwick::{InitialAttitude, Madgwick, MadgwickSettings, MadgwickVariant};
use nalgebra::Vector3;
use wasm_bindgen::prelude::*;

/// Madgwick's filter (IMU or MARG variant), stepped from JavaScript.
#[wasm_bindgen]
pub struct AttitudeFilter {
    filter: Madgwick,
}

#[wasm_bindgen]
impl AttitudeFilter {
    /// A filter with gain `beta` (rad/s, [0, 10]) and `variant` "marg" (default) or "imu",
    /// starting at the identity (device frame = north-west-up, as the `ahrs` package does).
    #[wasm_bindgen(constructor)]
    pub fn new(beta: f64, #[wasm_bindgen(unchecked_optional_param_type = "\"marg\" | \"imu\"")] variant: Option<String>) -> Result<AttitudeFilter, JsError> {
        let variant = match variant.as_deref() {
            None | Some("marg") => MadgwickVariant::Marg,
            Some("imu") => MadgwickVariant::Imu,
            Some(v) => return Err(JsError::new(&format!("variant '{v}': expected \"marg\" or \"imu\""))),
        };
        let settings = MadgwickSettings { beta, variant, initial: InitialAttitude::Identity, ..Default::default() };
        settings.validate().map_err(|e| JsError::new(&e.to_string()))?;
        Ok(AttitudeFilter { filter: Madgwick::new(settings) })
    }

    /// One step: gyroscope (rad/s), accelerometer (any unit, normalised), magnetometer (any
    /// unit; all zero: an IMU step), interval `dt_s` (s). False when rejected (non-finite
    /// values, an interval outside (0, 1] s): the attitude is unchanged.
    #[allow(clippy::too_many_arguments)]
    pub fn update(&mut self, gx: f64, gy: f64, gz: f64, ax: f64, ay: f64, az: f64, mx: f64, my: f64, mz: f64, dt_s: f64) -> bool {
        let m = Vector3::new(mx, my, mz);
        let mag = (m != Vector3::zeros()).then_some(m);
        self.filter.update(&Vector3::new(gx, gy, gz), &Vector3::new(ax, ay, az), mag.as_ref(), dt_s).is_ok()
    }

    /// The attitude as `[w, x, y, z]`, rotation device → north-west-up (Madgwick's frame).
    pub fn quaternion(&self) -> Vec<f64> {
        let q = self.filter.quaternion_nwu();
        vec![q.w, q.i, q.j, q.k]
    }
}
