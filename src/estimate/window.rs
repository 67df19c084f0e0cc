//! Raw IMU samples kept for event windows, and statistics over a time span of them.

use super::ring::Ring;
use crate::frame::{vec3, Vec3};

/// One raw IMU sample in the ring buffer.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ImuRecord {
    pub time_s: f64,
    pub accelerometer_mps2: [f64; 3],
    pub gyroscope_dps: [f64; 3],
    /// Sums of the accelerometer (m/s²) and the gyroscope (deg/s) over this sample and every one
    /// before it: a window's means are two lookups instead of a loop (each speed-change span
    /// takes nine windows, one per speedometer lag). In f64 the sums lose nothing that matters:
    /// after a day at 400 Hz they are ≈ 3·10⁸ m/s², a window mean's rounding ≈ 10⁻⁹ m/s².
    running_accelerometer: Vec3,
    running_gyroscope: Vec3,
}

impl ImuRecord {
    /// The record of a sample that follows `previous` (`None`: the first).
    pub(crate) fn after(
        previous: Option<&ImuRecord>,
        time_s: f64,
        accelerometer_mps2: [f64; 3],
        gyroscope_dps: [f64; 3],
    ) -> ImuRecord {
        let (acc, gyro) = previous.map_or((Vec3::zeros(), Vec3::zeros()), |p| {
            (p.running_accelerometer, p.running_gyroscope)
        });
        ImuRecord {
            time_s,
            accelerometer_mps2,
            gyroscope_dps,
            running_accelerometer: acc + vec3(accelerometer_mps2),
            running_gyroscope: gyro + vec3(gyroscope_dps),
        }
    }
}

/// Statistics of the samples with `start_s ≤ t ≤ end_s`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WindowStats {
    pub mean_accelerometer_mps2: Vec3,
    /// Mean of (gyroscope − bias), deg/s.
    pub mean_rate_dps: Vec3,
}

/// Index of the first sample with `time_s ≥ t_s` (binary search on increasing times); `None` when
/// the ring is empty or its oldest sample is after `t_s` (the ring does not reach back to `t_s`).
fn first_index_at_or_after(ring: &Ring<ImuRecord>, t_s: f64) -> Option<usize> {
    let oldest = ring.get(0)?;
    if oldest.time_s > t_s {
        return None;
    }
    Some(partition_point(ring, 0, |r| r.time_s < t_s))
}

/// The first index from `lo` on where `before` is false (it must be true up to some index and
/// false after it), by binary search.
fn partition_point(
    ring: &Ring<ImuRecord>,
    lo: usize,
    before: impl Fn(&ImuRecord) -> bool,
) -> usize {
    let (mut lo, mut hi) = (lo, ring.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        if ring.get(mid).is_some_and(&before) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Statistics over `[start_s, end_s]`; `None` when the ring does not reach back to `start_s`
/// or holds fewer than 3 samples in the span.
pub(crate) fn window_stats(
    ring: &Ring<ImuRecord>,
    start_s: f64,
    end_s: f64,
    gyro_bias_dps: Vec3,
) -> Option<WindowStats> {
    let lo = first_index_at_or_after(ring, start_s)?;
    let end = partition_point(ring, lo, |r| r.time_s <= end_s);
    let n = end - lo;
    if n < 3 {
        return None;
    }
    let (first, last) = (ring.get(lo)?, ring.get(end - 1)?);
    let acc =
        last.running_accelerometer - first.running_accelerometer + vec3(first.accelerometer_mps2);
    let gyro = last.running_gyroscope - first.running_gyroscope + vec3(first.gyroscope_dps);
    let n = n as f64;
    Some(WindowStats {
        mean_accelerometer_mps2: acc / n,
        mean_rate_dps: gyro / n - gyro_bias_dps,
    })
}

/// Statistics of a braking: steady window `[t0, t1]` and braking `[t1, t2]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BrakingStats {
    /// Mean accelerometer in the steady window (m_I), m/s².
    pub mean_steady_mps2: Vec3,
    /// Mean accelerometer during the braking (m_II), m/s².
    pub mean_braking_mps2: Vec3,
    /// Mean attitude during the braking relative to the mean attitude of the steady window:
    /// mean of ∫(ω − bias)dt over II minus over I, small-angle rotation vector, rad.
    pub attitude_change_rad: Vec3,
    /// Mean of (gyroscope − bias) over both windows, deg/s.
    pub mean_rate_dps: Vec3,
}

/// Braking statistics; `None` when the ring does not reach back to `t0` or a window has fewer than
/// 3 samples.
pub(crate) fn braking_stats(
    ring: &Ring<ImuRecord>,
    t0: f64,
    t1: f64,
    t2: f64,
    gyro_bias_dps: Vec3,
) -> Option<BrakingStats> {
    let lo = first_index_at_or_after(ring, t0)?;
    let (mut n1, mut n2) = (0usize, 0usize);
    let (mut acc1, mut acc2) = (Vec3::zeros(), Vec3::zeros());
    let (mut att1, mut att2) = (Vec3::zeros(), Vec3::zeros());
    let mut rate = Vec3::zeros();
    let mut attitude = Vec3::zeros();
    let mut prev_t = f64::NAN;
    let mut add = |r: &ImuRecord| {
        if r.time_s > t2 {
            return false;
        }
        let a = vec3(r.accelerometer_mps2);
        let w = vec3(r.gyroscope_dps) - gyro_bias_dps;
        if prev_t.is_finite() {
            attitude += w.map(f64::to_radians) * (r.time_s - prev_t);
        }
        prev_t = r.time_s;
        rate += w;
        if r.time_s < t1 {
            n1 += 1;
            acc1 += a;
            att1 += attitude;
        } else {
            n2 += 1;
            acc2 += a;
            att2 += attitude;
        }
        true
    };
    let (older, newer) = ring.slices_from(lo);
    let _ = older.iter().all(&mut add) && newer.iter().all(&mut add);
    if n1 < 3 || n2 < 3 {
        return None;
    }
    let (f1, f2) = (n1 as f64, n2 as f64);
    Some(BrakingStats {
        mean_steady_mps2: acc1 / f1,
        mean_braking_mps2: acc2 / f2,
        attitude_change_rad: att2 / f2 - att1 / f1,
        mean_rate_dps: rate / (f1 + f2),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_over_a_span_with_rotation() {
        let mut ring = Ring::new(1000);
        for k in 0..500 {
            let t = k as f64 * 0.01;
            let acc = [if t >= 2.0 { 1.0 } else { 0.0 }, 0.0, 9.8];
            let gyro = [0.0, 0.0, 2.0 + 1.0]; // 1 deg/s bias
            ring.push(ImuRecord::after(ring.newest(), t, acc, gyro));
        }
        let s = window_stats(&ring, 2.0, 3.0, Vec3::new(0.0, 0.0, 1.0)).unwrap();
        assert!((s.mean_accelerometer_mps2.x - 1.0).abs() < 1e-12);
        assert!((s.mean_rate_dps.z - 2.0).abs() < 1e-12);
        assert!(window_stats(&ring, -1.0, 1.0, Vec3::zeros()).is_none());
        // Steady 1–2 s, braking 2–3 s: the rate 2 deg/s (after bias) turns the attitude by 2°
        // between the window means (mean time 1.5 s vs 2.5 s → 1 s × 2 deg/s).
        let b = braking_stats(&ring, 1.0, 2.0, 3.0, Vec3::new(0.0, 0.0, 1.0)).unwrap();
        assert!((b.mean_braking_mps2 - b.mean_steady_mps2 - Vec3::x()).norm() < 1e-12);
        assert!(
            (b.attitude_change_rad.z.to_degrees() - 2.0).abs() < 0.03,
            "{b:?}"
        );
    }
}
