//! The dashboard's `Session`: one whole ride, the estimator fed from it in chunks, and what the
//! page draws (decimated columns, spectra, convergence, truth comparison) and exports.

use js_sys::{Array, Float64Array, Uint8Array};
use serde::Serialize;
use wasm_bindgen::prelude::*;

use crate::analysis::{self, Calibration, Columns, SparseSeries};
use crate::estimate::{Estimator, Settings};
use crate::read::{PushReader, Ride};
use crate::{Error, Sample, Warning};

use super::{canonical_csv, estimator_from_js, ride::read_files, set_key, to_js};

/// Frequencies the spectrum covers, hertz: cadence lies well below this.
const SPECTRUM_MAX_HZ: f64 = 5.0;
/// Frequency step of the spectrum, hertz.
const SPECTRUM_STEP_HZ: f64 = 0.02;
/// Distance over which the slope is taken, metres.
const SLOPE_SPAN_M: f64 = 60.0;

/// One ride in the page: its samples, the estimator fed from them, and what the plots need.
#[wasm_bindgen]
pub struct Session {
    samples: Vec<Sample>,
    columns: Columns,
    source_name: String,
    format: String,
    warnings: Vec<Warning>,
    #[cfg(feature = "sim")]
    truth: Option<crate::sim::Truth>,
    estimator: Option<Estimator>,
    fed: usize,
    bike_frame: Option<Columns>,
    altitude: SparseSeries,
    slope: SparseSeries,
}

#[derive(Serialize)]
struct Info<'a> {
    source_name: &'a str,
    format: &'a str,
    samples: usize,
    duration_s: f64,
    warnings: &'a [Warning],
    has_speed: bool,
    has_cadence: bool,
    has_pressure: bool,
}

/// `[time, value, ...]` as an array of `Float64Array`s.
fn float_arrays<'a>(arrays: impl IntoIterator<Item = &'a [f64]>) -> Array {
    arrays
        .into_iter()
        .map(|a| JsValue::from(Float64Array::from(a)))
        .collect()
}

impl Session {
    fn from_ride(ride: Ride) -> crate::Result<Session> {
        let mut session = Session::new(ride.samples, ride.source_name, ride.format)?;
        session.warnings = ride.warnings;
        Ok(session)
    }

    fn new(samples: Vec<Sample>, source_name: String, format: String) -> crate::Result<Session> {
        if samples.is_empty() {
            return Err(Error::InvalidArgument(format!(
                "{source_name}: the file holds no samples"
            )));
        }
        let columns = Columns::from_samples(&samples);
        let altitude = analysis::altitude_profile(
            &columns.pressure_pa,
            Settings::default().altitude_time_constant_s,
        );
        let slope = analysis::slope_percent(&altitude, &columns.speed_mps, SLOPE_SPAN_M);
        Ok(Session {
            samples,
            columns,
            source_name,
            format,
            warnings: Vec::new(),
            #[cfg(feature = "sim")]
            truth: None,
            estimator: None,
            fed: 0,
            bike_frame: None,
            altitude,
            slope,
        })
    }

    fn estimator(&self) -> crate::Result<&Estimator> {
        self.estimator.as_ref().ok_or_else(|| {
            Error::InvalidArgument("no estimation started: call start(settings) first".into())
        })
    }

    /// The current estimate as a calibration, or an error saying why there is none yet.
    fn calibration(&self) -> crate::Result<Calibration> {
        Calibration::from_estimate(&self.estimator()?.estimate(), &self.source_name)
    }

    fn dense(&self, name: &str) -> crate::Result<&[f64]> {
        let (columns, base) = match name.strip_prefix("bf_") {
            Some(base) => (
                self.bike_frame.as_ref().ok_or_else(|| {
                    Error::InvalidArgument(format!(
                        "{name}: no bike-frame data before the mounting is known"
                    ))
                })?,
                base,
            ),
            None => (&self.columns, name),
        };
        columns
            .dense(base)
            .ok_or_else(|| Error::InvalidArgument(format!("unknown column {name:?}")))
    }

    fn sparse(&self, name: &str) -> crate::Result<&SparseSeries> {
        match name {
            "altitude_m" => Ok(&self.altitude),
            "slope_percent" => Ok(&self.slope),
            _ => self
                .columns
                .sparse(name)
                .ok_or_else(|| Error::InvalidArgument(format!("unknown channel {name:?}"))),
        }
    }

    #[cfg(feature = "sim")]
    fn truth_rotation(&self) -> Option<[[f64; 3]; 3]> {
        self.truth.as_ref().map(|t| t.rotation_sf_to_bf)
    }

    #[cfg(not(feature = "sim"))]
    fn truth_rotation(&self) -> Option<[[f64; 3]; 3]> {
        None
    }
}

#[wasm_bindgen]
impl Session {
    /// Reads one ride from one or more files (a phone export may come as several CSVs).
    /// `names[i]` is the file name of `files[i]`. A file that cannot be read gives an `Error`
    /// saying which file, line and column.
    pub fn read(names: Vec<String>, files: Vec<Uint8Array>) -> Result<Session, JsError> {
        Ok(Session::from_ride(read_files(names, files)?)?)
    }

    /// Simulates a ride of the named scenario (see `scenarioNames()`), with its truth kept for
    /// comparison (cargo feature `sim`: the package's `veloframe/sim` entry).
    #[cfg(feature = "sim")]
    pub fn simulate(scenario: &str, seed: u64, duration_s: f64) -> Result<Session, JsError> {
        let (ride, name) = super::sim::simulate(scenario, seed, duration_s)?;
        let mut session = Session::new(ride.samples, name, "simulation".to_string())?;
        session.truth = Some(ride.truth);
        Ok(session)
    }

    /// Number of samples in the ride.
    #[wasm_bindgen(js_name = sampleCount)]
    pub fn sample_count(&self) -> usize {
        self.samples.len()
    }

    /// First and last sample time, seconds.
    #[wasm_bindgen(js_name = timeRange)]
    pub fn time_range(&self) -> Vec<f64> {
        let t = &self.columns.time_s;
        vec![
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(0.0),
        ]
    }

    /// What the ride is: `{source_name, format, samples, duration_s, warnings, has_speed, ...}`.
    pub fn info(&self) -> Result<JsValue, JsError> {
        let range = self.time_range();
        to_js(&Info {
            source_name: &self.source_name,
            format: &self.format,
            samples: self.samples.len(),
            duration_s: range[1] - range[0],
            warnings: &self.warnings,
            has_speed: !self.columns.speed_mps.time_s.is_empty(),
            has_cadence: !self.columns.cadence_rpm.time_s.is_empty(),
            has_pressure: !self.columns.pressure_pa.time_s.is_empty(),
        })
    }

    /// Starts (or restarts) the estimation with these settings (`undefined`: defaults).
    pub fn start(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Settings | undefined")] settings: JsValue,
    ) -> Result<(), JsError> {
        self.estimator = Some(estimator_from_js(settings)?);
        self.fed = 0;
        self.bike_frame = None;
        Ok(())
    }

    /// Feeds up to `max_samples` more samples to the estimator; returns how many it has had in
    /// all (equal to `sampleCount()` when done).
    pub fn feed(&mut self, max_samples: usize) -> Result<usize, JsError> {
        let end = self
            .fed
            .saturating_add(max_samples.max(1))
            .min(self.samples.len());
        let estimator = self
            .estimator
            .as_mut()
            .ok_or_else(|| Error::InvalidArgument("feed: call start(settings) first".into()))?;
        estimator.update_batch(&self.samples[self.fed..end]);
        self.fed = end;
        Ok(end)
    }

    /// After the last `feed`: computes the bike-frame columns when the mounting is known.
    pub fn finish(&mut self) {
        self.bike_frame = self
            .calibration()
            .ok()
            .map(|c| Columns::from_samples(&analysis::bike_frame_samples(&self.samples, &c)));
    }

    /// Whether the bike-frame columns (`bf_...`) exist.
    #[wasm_bindgen(js_name = hasBikeFrame)]
    pub fn has_bike_frame(&self) -> bool {
        self.bike_frame.is_some()
    }

    /// The estimator's current result (status, reasons, rotation, biases, ...).
    #[wasm_bindgen(unchecked_return_type = "Estimate")]
    pub fn estimate(&self) -> Result<JsValue, JsError> {
        to_js(&self.estimator()?.estimate())
    }

    /// Every event the estimator saw (kind, start_s, end_s, accepted, reason, vector_sf).
    pub fn events(&self) -> Result<JsValue, JsError> {
        to_js(self.estimator()?.events())
    }

    /// The estimate over time (time_s, rotation, roll/pitch/yaw, biases, status).
    pub fn history(&self) -> Result<JsValue, JsError> {
        to_js(self.estimator()?.history())
    }

    /// The simulated ride's truth, or `undefined` for a ride read from a file.
    pub fn truth(&self) -> Result<JsValue, JsError> {
        #[cfg(feature = "sim")]
        if let Some(t) = &self.truth {
            return to_js(t);
        }
        Ok(JsValue::UNDEFINED)
    }

    /// For a simulated ride: the truth next to the estimate and the error in degrees; `null`
    /// for a ride read from a file.
    #[wasm_bindgen(js_name = truthComparison)]
    pub fn truth_comparison(&self) -> Result<JsValue, JsError> {
        #[cfg(feature = "sim")]
        if let Some(t) = &self.truth {
            let estimate = self.estimator.as_ref().map(|e| e.estimate());
            return to_js(&analysis::compare_estimate_with_truth(
                estimate.as_ref(),
                t,
            )?);
        }
        Ok(JsValue::NULL)
    }

    /// How the mounting estimate converged: `[time, angle_deg]` (`Float64Array`s), the geodesic
    /// angle of each history snapshot to the truth (simulated rides) or to the final estimate;
    /// `null` when there is no reference yet.
    pub fn convergence(&self) -> Result<JsValue, JsError> {
        Ok(
            match analysis::convergence_deg(self.estimator()?, self.truth_rotation()) {
                Some(s) => float_arrays([s.time_s.as_slice(), &s.value]).into(),
                None => JsValue::NULL,
            },
        )
    }

    /// Dense columns reduced for display to about `2 · buckets` points in `[x0, x1]` seconds
    /// (min/max per bucket): `[time, column0, column1, ...]` as `Float64Array`s. Columns are
    /// `acc_x_mps2` … `gyro_z_dps`, or `bf_acc_x_mps2` … (bike frame, after `finish()`).
    #[wasm_bindgen(js_name = decimatedDense)]
    pub fn decimated_dense(
        &self,
        names: Vec<String>,
        x0: f64,
        x1: f64,
        buckets: usize,
    ) -> Result<Array, JsError> {
        let series = names
            .iter()
            .map(|n| self.dense(n))
            .collect::<crate::Result<Vec<_>>>()?;
        let d = analysis::decimate_min_max(&self.columns.time_s, &series, x0, x1, buckets)?;
        Ok(float_arrays(
            std::iter::once(d.time_s.as_slice()).chain(d.values.iter().map(Vec::as_slice)),
        ))
    }

    /// One sparse channel (`speed_mps`, `cadence_rpm`, `pressure_pa`, `altitude_m`,
    /// `slope_percent`) reduced for display: `[time, value]` as `Float64Array`s.
    #[wasm_bindgen(js_name = decimatedSparse)]
    pub fn decimated_sparse(
        &self,
        name: &str,
        x0: f64,
        x1: f64,
        buckets: usize,
    ) -> Result<Array, JsError> {
        let s = self.sparse(name)?;
        let d = analysis::decimate_min_max(&s.time_s, &[&s.value], x0, x1, buckets)?;
        Ok(float_arrays([d.time_s.as_slice(), &d.values[0]]))
    }

    /// The gyroscope spectrum of `[window_start_s, window_start_s + window_s)`:
    /// `{frequency_hz, amplitude_dps: [x, y, z], cadence_hz, window_start_s, window_end_s, samples}`.
    pub fn spectrum(&self, window_start_s: f64, window_s: f64) -> Result<JsValue, JsError> {
        let s = analysis::gyroscope_spectrum(
            &self.samples,
            window_start_s,
            window_s,
            SPECTRUM_MAX_HZ,
            SPECTRUM_STEP_HZ,
        )?;
        // The numbers as typed arrays, the rest through serde.
        let object = to_js(&s)?;
        set_key(
            &object,
            "frequency_hz",
            &Float64Array::from(&s.frequency_hz[..]),
        )?;
        let amplitudes = float_arrays(s.amplitude_dps.iter().map(Vec::as_slice));
        set_key(&object, "amplitude_dps", &amplitudes)?;
        Ok(object)
    }

    /// The calibration as JSON (`schema: "veloframe.calibration/1"`); an `Error` when the mounting
    /// is not known yet.
    #[wasm_bindgen(js_name = calibrationJson)]
    pub fn calibration_json(&self) -> Result<String, JsError> {
        Ok(self.calibration()?.to_json())
    }

    /// The ride as read (sensor frame) as canonical CSV: lets the page save the demo ride as a
    /// file that any reader of the format takes back.
    #[wasm_bindgen(js_name = rideCsv)]
    pub fn ride_csv(&self) -> Result<String, JsError> {
        Ok(canonical_csv(&self.samples)?)
    }

    /// The ride in the bike frame as canonical CSV (biases removed, rotated); an `Error` when the
    /// mounting is not known yet.
    #[wasm_bindgen(js_name = bikeFrameCsv)]
    pub fn bike_frame_csv(&self) -> Result<String, JsError> {
        let c = self.calibration()?;
        Ok(canonical_csv(&analysis::bike_frame_samples(
            &self.samples,
            &c,
        ))?)
    }
}

/// One ride file given piece by piece (`push` each piece in order, then `session()`), so that the
/// page can show how far the parse has got; the canonical CSV is parsed as the pieces come, and
/// the file is never copied whole into the module. The session is the one `Session.read` gives
/// for the whole file.
#[wasm_bindgen]
pub struct SessionReader {
    reader: PushReader,
}

#[wasm_bindgen]
impl SessionReader {
    /// A reader for the file called `name` (the name errors and warnings give) of `size_bytes`
    /// bytes (0 if unknown).
    #[wasm_bindgen(constructor)]
    pub fn new(name: &str, size_bytes: usize) -> SessionReader {
        SessionReader {
            reader: PushReader::with_expected_bytes(name, size_bytes),
        }
    }

    /// Takes the next piece of the file.
    pub fn push(&mut self, bytes: &[u8]) {
        self.reader.push(bytes);
    }

    /// After the last piece: the session, or the `Error` `Session.read` gives for the whole file
    /// (this reader is used up either way).
    pub fn session(self) -> Result<Session, JsError> {
        Ok(Session::from_ride(self.reader.finish()?)?)
    }
}
