//! The npm package's streaming `Estimator`: samples in as columns, the estimate out as the same
//! object `veloframe estimate --json` prints (without `input`).

use wasm_bindgen::prelude::*;

use crate::analysis::Calibration;
use crate::estimate::Estimator;

use super::{columns_from_js, estimator_from_js, to_js};

/// A streaming estimator (JS class `Estimator`): push samples as they come, ask for the estimate
/// at any time.
#[wasm_bindgen(js_name = Estimator)]
pub struct StreamingEstimator {
    estimator: Estimator,
}

#[wasm_bindgen(js_class = Estimator)]
impl StreamingEstimator {
    /// An estimator with these settings (`Settings`; `undefined`: the defaults; missing fields:
    /// defaults). Typed `any` in TypeScript: an `unchecked_param_type` would make it required.
    /// An unknown or out-of-range setting is an `Error` naming it.
    #[wasm_bindgen(constructor)]
    pub fn new(settings: Option<JsValue>) -> Result<StreamingEstimator, JsError> {
        Ok(StreamingEstimator {
            estimator: estimator_from_js(settings.unwrap_or(JsValue::UNDEFINED))?,
        })
    }

    /// Feeds samples, one typed array per channel (see `Columns`), in time order; returns the
    /// number of samples seen in all. A channel of the wrong length, a missing IMU channel or an
    /// unknown value type is an `Error` naming the channel, and nothing is fed.
    pub fn push(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Columns")] columns: JsValue,
    ) -> Result<f64, JsError> {
        let samples = columns_from_js(&columns)?.to_samples()?;
        self.estimator.update_batch(&samples);
        // A u64 count as a JS number (exact below 2^53 samples).
        Ok(self.estimator.estimate().samples_seen as f64)
    }

    /// The current estimate (status, reasons, rotation, biases, events, …).
    #[wasm_bindgen(unchecked_return_type = "Estimate")]
    pub fn estimate(&self) -> Result<JsValue, JsError> {
        to_js(&self.estimator.estimate())
    }

    /// Forgets every sample; keeps the settings.
    pub fn reset(&mut self) -> Result<(), JsError> {
        self.estimator = Estimator::new(self.estimator.settings().clone())?;
        Ok(())
    }

    /// The current estimate as a calibration file object (`"schema": "veloframe.calibration/1"`)
    /// for the ride `source_name`; an `Error` saying why while the mounting is not known.
    #[wasm_bindgen(unchecked_return_type = "Calibration")]
    pub fn calibration(&self, source_name: Option<String>) -> Result<JsValue, JsError> {
        let name = source_name.unwrap_or_default();
        to_js(&Calibration::from_estimate(
            &self.estimator.estimate(),
            &name,
        )?)
    }
}
