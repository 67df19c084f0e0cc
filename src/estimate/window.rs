//! The recent IMU samples kept for event windows, and statistics over a time span of them.

use super::ring::Ring;
use crate::frame::Vec3;
use nalgebra::{Matrix3, Vector6};

/// Sums over some IMU samples.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    /// Σ accelerometer, m/s².
    accelerometer_mps2: Vec3,
    /// Σ gyroscope, deg/s.
    gyroscope_dps: Vec3,
    /// Σ of the raw attitude (the gyroscope integrated from the ride's start, bias included), deg.
    attitude_deg: Vec3,
    /// Σ of the sample times, s.
    time_s: f64,
    /// Σ ω ωᵀ of the gyroscope (xx, yy, zz, xy, xz, yz), deg²/s².
    gyroscope_outer: Vector6<f64>,
}

fieldwise_sums!(Sums {
    accelerometer_mps2,
    gyroscope_dps,
    attitude_deg,
    time_s,
    gyroscope_outer
});

/// The six distinct products of `ω ωᵀ`.
#[inline]
fn outer6(w: &Vec3) -> Vector6<f64> {
    Vector6::new(
        w.x * w.x,
        w.y * w.y,
        w.z * w.z,
        w.x * w.y,
        w.x * w.z,
        w.y * w.z,
    )
}

/// The symmetric matrix of six sums.
fn symmetric(v: &Vector6<f64>) -> Matrix3<f64> {
    Matrix3::new(v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2])
}

/// One IMU sample in the ring: its time and the sums over every sample before it.
#[derive(Debug, Clone, Copy, Default)]
struct ImuRecord {
    time_s: f64,
    before: Sums,
}

/// The recent IMU samples (a fixed-capacity ring) as running sums: every window statistic is a few
/// binary searches and one difference instead of a loop over the window — each speed-change span
/// takes nine windows and each braking nine pairs, one per speedometer lag. In f64 the sums lose
/// nothing that matters: after a day at 400 Hz the largest, the sum of times, is ≈ 10¹² s, and a
/// window mean's rounding stays below 10⁻⁶ of its unit (the sums of ω ωᵀ reach ≈ 10¹² deg²/s²
/// only at a steady 170 °/s all day).
#[derive(Debug, Clone)]
pub(crate) struct RecentImu {
    ring: Ring<ImuRecord>,
    /// The sums over every sample so far.
    total: Sums,
    /// The raw attitude at the last sample, deg.
    attitude_deg: Vec3,
}

impl RecentImu {
    /// Keeps the last `capacity` samples.
    pub(crate) fn new(capacity: usize) -> RecentImu {
        RecentImu {
            ring: Ring::new(capacity),
            total: Sums::default(),
            attitude_deg: Vec3::zeros(),
        }
    }

    /// Adds a sample (times increasing).
    #[inline]
    pub(crate) fn push(&mut self, time_s: f64, accelerometer_mps2: Vec3, gyroscope_dps: Vec3) {
        let dt = self.ring.last().map_or(0.0, |last| time_s - last.time_s);
        self.ring.push(ImuRecord {
            time_s,
            before: self.total,
        });
        self.attitude_deg += gyroscope_dps * dt;
        self.total = self.total
            + Sums {
                accelerometer_mps2,
                gyroscope_dps,
                attitude_deg: self.attitude_deg,
                time_s,
                gyroscope_outer: outer6(&gyroscope_dps),
            };
    }

    /// The sums before the `i`-th oldest sample kept (`len`: all of them).
    fn before(&self, i: usize) -> Option<Sums> {
        if i == self.ring.len() {
            Some(self.total)
        } else {
            self.ring.get(i).map(|r| r.before)
        }
    }

    /// The sums over the samples `lo..end` and their number; `None` for an empty run.
    fn run(&self, lo: usize, end: usize) -> Option<(Sums, f64)> {
        if end <= lo {
            return None;
        }
        Some((self.before(end)? - self.before(lo)?, (end - lo) as f64))
    }

    /// Index of the first sample with `time_s ≥ t_s`; `None` when nothing is kept or the oldest
    /// sample kept is after `t_s` (the samples kept do not reach back to `t_s`).
    fn first_index_at_or_after(&self, t_s: f64) -> Option<usize> {
        if self.ring.get(0)?.time_s > t_s {
            return None;
        }
        Some(self.partition_point(0, |t| t < t_s))
    }

    /// The first index from `lo` on whose time fails `before` (true up to some index and false
    /// after it), by binary search.
    fn partition_point(&self, lo: usize, before: impl Fn(f64) -> bool) -> usize {
        let (mut lo, mut hi) = (lo, self.ring.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.ring.get(mid).is_some_and(|r| before(r.time_s)) {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// Statistics of the samples with `start_s ≤ t ≤ end_s`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WindowStats {
    pub mean_accelerometer_mps2: Vec3,
    /// Mean of (gyroscope − bias), deg/s.
    pub mean_rate_dps: Vec3,
    /// Mean attitude, ∫(ω − bias)dt from the ride's start (small-angle rotation vector), deg: only
    /// differences between windows mean something.
    pub mean_attitude_deg: Vec3,
    /// Mean of (gyroscope − bias)(gyroscope − bias)ᵀ, deg²/s².
    pub mean_rate_outer_dps2: Matrix3<f64>,
}

/// Statistics over `[start_s, end_s]`; `None` when the samples kept do not reach back to `start_s`
/// or holds fewer than 3 samples in the span.
pub(crate) fn window_stats(
    recent: &RecentImu,
    start_s: f64,
    end_s: f64,
    gyro_bias_dps: Vec3,
) -> Option<WindowStats> {
    let lo = recent.first_index_at_or_after(start_s)?;
    let end = recent.partition_point(lo, |t| t <= end_s);
    if end - lo < 3 {
        return None;
    }
    let (w, n) = recent.run(lo, end)?;
    let mean_gyro = w.gyroscope_dps / n;
    let b = gyro_bias_dps;
    Some(WindowStats {
        mean_accelerometer_mps2: w.accelerometer_mps2 / n,
        mean_rate_dps: mean_gyro - b,
        mean_attitude_deg: mean_attitude_deg(&w, n, gyro_bias_dps),
        mean_rate_outer_dps2: symmetric(&w.gyroscope_outer) / n
            - mean_gyro * b.transpose()
            - b * mean_gyro.transpose()
            + b * b.transpose(),
    })
}

/// The mean over some samples of the attitude `∫(ω − bias)dt` from the ride's start, deg.
fn mean_attitude_deg(w: &Sums, n: f64, gyro_bias_dps: Vec3) -> Vec3 {
    (w.attitude_deg - gyro_bias_dps * w.time_s) / n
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
    recent: &RecentImu,
    t0: f64,
    t1: f64,
    t2: f64,
    gyro_bias_dps: Vec3,
) -> Option<BrakingStats> {
    let lo = recent.first_index_at_or_after(t0)?;
    let mid = recent.partition_point(lo, |t| t < t1);
    let end = recent.partition_point(mid, |t| t <= t2);
    if mid - lo < 3 || end - mid < 3 {
        return None;
    }
    let ((steady, n1), (braking, n2)) = (recent.run(lo, mid)?, recent.run(mid, end)?);
    // The attitude from the ride's start averaged over each window: what came before `lo` is the
    // same in both means and cancels in their difference.
    let attitude = |w: &Sums, n: f64| mean_attitude_deg(w, n, gyro_bias_dps);
    Some(BrakingStats {
        mean_steady_mps2: steady.accelerometer_mps2 / n1,
        mean_braking_mps2: braking.accelerometer_mps2 / n2,
        attitude_change_rad: (attitude(&braking, n2) - attitude(&steady, n1)).map(f64::to_radians),
        mean_rate_dps: (steady.gyroscope_dps + braking.gyroscope_dps) / (n1 + n2) - gyro_bias_dps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::vec3;

    /// The statistics the running sums give equal a direct loop over the window's samples, on a
    /// ring that has wrapped (the records before the windows are gone), with uneven times.
    #[test]
    fn running_sums_give_the_windows_loop() {
        let mut recent = RecentImu::new(1000);
        let mut kept = Ring::new(1000);
        let mut t = 0.0;
        for k in 0..2000u32 {
            t += 0.01 + 0.002 * f64::from(k % 3);
            let x = f64::from(k);
            let acc = [
                (0.1 * x).sin(),
                0.5 + (0.07 * x).cos(),
                9.8 + 0.01 * x.sqrt(),
            ];
            let gyro = [
                3.0 * (0.05 * x).sin(),
                -1.0 + (0.3 * x).cos(),
                0.2 * (0.01 * x).sin(),
            ];
            recent.push(t, vec3(acc), vec3(gyro));
            kept.push((t, acc, gyro));
        }
        let bias = Vec3::new(0.3, -0.2, 0.1);
        let (t0, t1, t2) = (t - 9.0, t - 5.5, t - 2.25);
        let inside: Vec<_> = kept.iter().filter(|r| r.0 >= t0).collect();
        let (mut n, mut acc, mut att, mut prev) =
            ([0.0; 2], [Vec3::zeros(); 2], [Vec3::zeros(); 2], None);
        let (mut attitude, mut rate) = (Vec3::zeros(), Vec3::zeros());
        let mut outer = Matrix3::zeros();
        for &&(time_s, a, g) in inside.iter().take_while(|r| r.0 <= t2) {
            let w = vec3(g) - bias;
            if time_s >= t1 {
                outer += w * w.transpose();
            }
            if let Some(p) = prev {
                attitude += w.map(f64::to_radians) * (time_s - p);
            }
            prev = Some(time_s);
            rate += w;
            let i = usize::from(time_s >= t1);
            n[i] += 1.0;
            acc[i] += vec3(a);
            att[i] += attitude;
        }
        let b = braking_stats(&recent, t0, t1, t2, bias).unwrap();
        let close = |a: Vec3, b: Vec3| (a - b).norm() <= 1e-9 * (1.0 + b.norm());
        assert!(close(b.mean_steady_mps2, acc[0] / n[0]));
        assert!(close(b.mean_braking_mps2, acc[1] / n[1]));
        assert!(
            close(b.attitude_change_rad, att[1] / n[1] - att[0] / n[0]),
            "{b:?}"
        );
        assert!(close(b.mean_rate_dps, rate / (n[0] + n[1])));
        let w = window_stats(&recent, t1, t2, bias).unwrap();
        assert!(close(w.mean_accelerometer_mps2, acc[1] / n[1]));
        let outer_err = (w.mean_rate_outer_dps2 - outer / n[1]).norm();
        assert!(outer_err <= 1e-9 * (1.0 + outer.norm()), "{w:?}");
        let oldest = kept.get(0).unwrap().0;
        assert!(braking_stats(&recent, oldest - 0.001, t1, t2, bias).is_none());
        assert!(braking_stats(&recent, oldest, t1, t2, bias).is_some());
    }

    #[test]
    fn stats_over_a_span_with_rotation() {
        let mut ring = RecentImu::new(1000);
        for k in 0..500 {
            let t = k as f64 * 0.01;
            let acc = Vec3::new(if t >= 2.0 { 1.0 } else { 0.0 }, 0.0, 9.8);
            let gyro = Vec3::new(0.0, 0.0, 2.0 + 1.0); // 1 deg/s bias
            ring.push(t, acc, gyro);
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
