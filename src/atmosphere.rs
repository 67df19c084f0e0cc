//! The International Standard Atmosphere's barometric formula: the one home of its constants.
//!
//! `h = 44330·(1 − (p/101325)^(1/5.255))` m (troposphere, ICAO), and its inverse. Near sea level
//! 1 Pa ≈ 8.3 cm.

/// Sea-level standard pressure, Pa.
pub const SEA_LEVEL_PRESSURE_PA: f64 = 101_325.0;
/// `T₀ / L` of the standard troposphere, m (288.15 K / 0.0065 K/m).
pub const ISA_SCALE_HEIGHT_M: f64 = 44_330.0;
/// `g·M / (R·L)` of the standard troposphere.
pub const ISA_EXPONENT: f64 = 5.255;

/// Altitude above sea level, m, of a pressure, Pa (ISA troposphere).
pub fn altitude_from_pressure_m(pressure_pa: f64) -> f64 {
    ISA_SCALE_HEIGHT_M * (1.0 - (pressure_pa / SEA_LEVEL_PRESSURE_PA).powf(1.0 / ISA_EXPONENT))
}

/// Pressure, Pa, at an altitude above sea level, m (ISA troposphere; 0 above its top).
pub fn pressure_from_altitude_pa(altitude_m: f64) -> f64 {
    SEA_LEVEL_PRESSURE_PA
        * (1.0 - altitude_m / ISA_SCALE_HEIGHT_M)
            .max(0.0)
            .powf(ISA_EXPONENT)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_formula_and_its_inverse_agree_and_match_published_figures() {
        assert_eq!(altitude_from_pressure_m(SEA_LEVEL_PRESSURE_PA), 0.0);
        // Standard atmosphere tables: 1000 m ↔ 89 875 Pa (to within the formula's rounding).
        assert!((pressure_from_altitude_pa(1000.0) - 89_875.0).abs() < 10.0);
        for h in [-300.0, 0.0, 250.0, 1500.0, 4000.0] {
            let back = altitude_from_pressure_m(pressure_from_altitude_pa(h));
            assert!((back - h).abs() < 1e-6, "{h} → {back}");
        }
        // Near sea level 1 Pa ≈ 8.3 cm.
        let dh = altitude_from_pressure_m(SEA_LEVEL_PRESSURE_PA - 1.0);
        assert!((dh - 0.083).abs() < 0.002, "{dh}");
    }
}
