//! The international barometric formula (ISA troposphere), the one place the crate converts between
//! pressure and altitude: `h = 44330·(1 − (p/101325)^(1/5.255))` m.

/// Sea-level standard pressure of the ISA, Pa.
pub const SEA_LEVEL_PRESSURE_PA: f64 = 101_325.0;
/// Height scale of the international barometric formula, m.
pub const BAROMETRIC_HEIGHT_SCALE_M: f64 = 44_330.0;
/// Exponent of the international barometric formula.
pub const BAROMETRIC_EXPONENT: f64 = 5.255;

/// Altitude above sea level for a pressure, m (international barometric formula; a negative
/// pressure is read as 0 Pa).
pub fn altitude_from_pressure_m(pressure_pa: f64) -> f64 {
    BAROMETRIC_HEIGHT_SCALE_M
        * (1.0 - (pressure_pa.max(0.0) / SEA_LEVEL_PRESSURE_PA).powf(1.0 / BAROMETRIC_EXPONENT))
}

/// Pressure at an altitude above sea level, Pa (the inverse of [`altitude_from_pressure_m`]; 0 Pa
/// above 44 330 m).
pub fn pressure_from_altitude_pa(altitude_m: f64) -> f64 {
    SEA_LEVEL_PRESSURE_PA
        * (1.0 - altitude_m / BAROMETRIC_HEIGHT_SCALE_M)
            .max(0.0)
            .powf(BAROMETRIC_EXPONENT)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barometric_formula_round_trips_and_has_the_sea_level_slope() {
        for h in [-50.0, 0.0, 120.0, 850.0, 3000.0] {
            assert!((altitude_from_pressure_m(pressure_from_altitude_pa(h)) - h).abs() < 1e-6);
        }
        assert_eq!(pressure_from_altitude_pa(0.0), SEA_LEVEL_PRESSURE_PA);
        // Near sea level 1 Pa ≈ 8.3 cm.
        let slope = altitude_from_pressure_m(101_324.0) - altitude_from_pressure_m(101_325.0);
        assert!((slope - 0.083).abs() < 0.002, "{slope}");
    }
}
