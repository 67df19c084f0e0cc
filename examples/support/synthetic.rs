//! A 100 Hz ride of phone-like values for the speed examples: six significant digits, noise from a
//! fixed xorshift (the same rows every run), speed at 1 Hz, pressure at 25 Hz.

use veloframe::Sample;

/// `rows` samples at 100 Hz.
pub fn phone_like_ride(rows: usize) -> Vec<Sample> {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut noise = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0
    };
    let round = |v: f64| (v * 1e6).round() / 1e6;
    (0..rows)
        .map(|i| {
            let t = i as f64 / 100.0;
            let mut s = Sample::imu(
                round(t),
                [
                    round(0.3 * noise()),
                    round(-0.2 + 0.3 * noise()),
                    round(9.81 + 0.5 * noise()),
                ],
                [
                    round(3.0 * noise()),
                    round(2.0 * noise()),
                    round(10.0 * noise()),
                ],
            );
            if i % 100 == 0 {
                s.speed_mps = Some(round(6.0 + noise()));
            }
            if i % 4 == 0 {
                s.pressure_pa = Some(round(101_000.0 + 10.0 * noise()));
            }
            s
        })
        .collect()
}
