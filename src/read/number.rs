//! The canonical CSV's numbers: `-?digits(.digits)?` read straight into a correctly rounded
//! `f64`, anything else left to `fast-float2`.
//!
//! Hand-written although `fast-float2` is correctly rounded already: its general parser (sign and
//! `+`, `inf`/`nan`, exponents, more than 19 digits, called out of line) was the largest single
//! cost of reading a ride, `parse_float_partial` 34 % of the CLI's CPU time on the 1-hour ride in
//! `perf`. Measured on that ride's 2.62 million numbers (shared 2-core machine, best of 5):
//! `fast_float2::parse_partial` 24.8 ns per number, [`parse_prefix`] 22.3 ns, `str::parse` 45 ns
//! (`VELOFRAME_RIDE=ride-1h.csv cargo test --release --lib number_speed -- --ignored
//! --nocapture`); inlined in the one-pass row reader the difference is larger, 183 ns against
//! 148 ns per line, and `veloframe estimate ride-1h.csv --jobs 1` went from 145 ms to 131 ms.
//! 57 % of those numbers have a mantissa up to 2^53 (one exact division); the rest (17
//! significant digits) go through Eisel–Lemire here; none fall back to `fast-float2`. Tried and
//! dropped: a variable-length 8-digit SWAR scan (30 ns per number) and classifying a whole line
//! into comma/digit/point bit sets first (305 ns per line): more instructions than the byte loop.
//!
//! The value is always the correctly rounded one, so it is bit for bit what `fast-float2` and
//! `str::parse::<f64>` give (the tests below compare them on generated numbers and on every cell
//! of a simulated ride).

/// `10^k` for `k` in `0..=22`: each one exact in an `f64` (5^22 < 2^53).
const POW10_F64: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `5^q` for `q` in `-22..=0`, normalised to 128 bits (high word first; below 0 rounded up): the
/// entries of `fast-float2`'s (and std's) Eisel–Lemire table for the exponents a canonical cell can
/// have, recomputed by a test.
const POWER_OF_FIVE_128: [(u64, u64); 23] = [
    (0xf1c90080baf72cb1, 0x5324c68b12dd6339),
    (0x971da05074da7bee, 0xd3f6fc16ebca5e04),
    (0xbce5086492111aea, 0x88f4bb1ca6bcf585),
    (0xec1e4a7db69561a5, 0x2b31e9e3d06c32e6),
    (0x9392ee8e921d5d07, 0x3aff322e62439fd0),
    (0xb877aa3236a4b449, 0x09befeb9fad487c3),
    (0xe69594bec44de15b, 0x4c2ebe687989a9b4),
    (0x901d7cf73ab0acd9, 0x0f9d37014bf60a11),
    (0xb424dc35095cd80f, 0x538484c19ef38c95),
    (0xe12e13424bb40e13, 0x2865a5f206b06fba),
    (0x8cbccc096f5088cb, 0xf93f87b7442e45d4),
    (0xafebff0bcb24aafe, 0xf78f69a51539d749),
    (0xdbe6fecebdedd5be, 0xb573440e5a884d1c),
    (0x89705f4136b4a597, 0x31680a88f8953031),
    (0xabcc77118461cefc, 0xfdc20d2b36ba7c3e),
    (0xd6bf94d5e57a42bc, 0x3d32907604691b4d),
    (0x8637bd05af6c69b5, 0xa63f9a49c2c1b110),
    (0xa7c5ac471b478423, 0x0fcf80dc33721d54),
    (0xd1b71758e219652b, 0xd3c36113404ea4a9),
    (0x83126e978d4fdf3b, 0x645a1cac083126ea),
    (0xa3d70a3d70a3d70a, 0x3d70a3d70a3d70a4),
    (0xcccccccccccccccc, 0xcccccccccccccccd),
    (0x8000000000000000, 0x0000000000000000),
];

/// `m / 10^k` correctly rounded (to nearest, ties to even) for `k <= 22` and any `m`: the
/// Eisel–Lemire algorithm as `fast-float2` and std run it (`compute_float`), for this range of
/// exponents only, where it never needs its slow fallback (that is only for exponents below -27
/// or above 55) and the result is always normal. Used for mantissas above 2^53 (43 % of the
/// 1-hour ride's numbers, 17 significant digits).
#[inline(always)]
fn decimal_to_f64(m: u64, k: usize) -> f64 {
    if m == 0 {
        return 0.0;
    }
    let q = -(k as i32);
    let lz = m.leading_zeros();
    let w = m << lz;
    let (hi5, lo5) = POWER_OF_FIVE_128[22 - k];
    // w · 5^q to 64 + 55 bits; the second product only when the first is ambiguous.
    let first = u128::from(w) * u128::from(hi5);
    let (mut lo, mut hi) = (first as u64, (first >> 64) as u64);
    const MASK: u64 = u64::MAX >> 55;
    if hi & MASK == MASK {
        let second_hi = ((u128::from(w) * u128::from(lo5)) >> 64) as u64;
        lo = lo.wrapping_add(second_hi);
        if second_hi > lo {
            hi += 1;
        }
    }
    let upperbit = (hi >> 63) as i32;
    let shift = upperbit + 64 - 52 - 3;
    let mut mantissa = hi >> shift;
    // power(q) = floor(q · log2(10)) + 63, as `fast-float2` computes it; minus the minimum exponent.
    let mut power2 = ((q.wrapping_mul(152_170 + 65_536) >> 16) + 63) + upperbit - lz as i32 + 1023;
    // An exact product halfway between two doubles: round to even (q in -4..=23 only can be one).
    if lo <= 1 && q >= -4 && mantissa & 3 == 1 && (mantissa << shift) == hi {
        mantissa &= !1;
    }
    mantissa += mantissa & 1;
    mantissa >>= 1;
    if mantissa >= 2 << 52 {
        mantissa = 1 << 52;
        power2 += 1;
    }
    debug_assert!((1..0x7FF).contains(&power2), "a normal double");
    f64::from_bits((mantissa & !(1 << 52)) | ((power2 as u64) << 52))
}

/// Whether the 8 bytes of `word` are all ASCII digits.
#[inline(always)]
fn is_8_digits(word: u64) -> bool {
    let a = word.wrapping_add(0x4646_4646_4646_4646);
    let b = word.wrapping_sub(0x3030_3030_3030_3030);
    (a | b) & 0x8080_8080_8080_8080 == 0
}

/// The value of 8 ASCII digits (the first byte the most significant).
#[inline(always)]
fn parse_8_digits(word: u64) -> u64 {
    let mut v = word - 0x3030_3030_3030_3030;
    v = v * 10 + (v >> 8);
    let v1 = (v & 0x0000_00FF_0000_00FF).wrapping_mul(100 + (1_000_000 << 32));
    let v2 = ((v >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32));
    u64::from((v1.wrapping_add(v2) >> 32) as u32)
}

/// Digits from `s[at..]` onto `mantissa` one at a time (wrapping: the caller rejects more than 19
/// digits); where they end.
#[inline(always)]
fn digits(s: &[u8], mut at: usize, mantissa: &mut u64) -> usize {
    while let Some(&b) = s.get(at) {
        let digit = b.wrapping_sub(b'0');
        if digit > 9 {
            break;
        }
        *mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(digit));
        at += 1;
    }
    at
}

/// The common shape at the start of `s`: `-?digits(.digits)?` with at least one digit and at
/// most 19, not followed by an exponent. Its value and length; `None` for anything else (which
/// `fast-float2` then reads), never a different value.
#[inline(always)]
fn parse_simple(s: &[u8]) -> Option<(f64, usize)> {
    let negative = s.first() == Some(&b'-');
    let start = usize::from(negative);
    let mut mantissa = 0u64;
    let int_end = digits(s, start, &mut mantissa);
    let mut end = int_end;
    let mut after_point = 0;
    if s.get(end) == Some(&b'.') {
        let fraction = end + 1;
        end = fraction;
        // The fraction's first 16 digits 8 at a time (the usual shortest round-trip number has
        // 15 to 17 significant digits), then one at a time.
        for _ in 0..2 {
            match s.get(end..end + 8) {
                Some(bytes) => {
                    let word = u64::from_le_bytes(bytes.try_into().expect("eight bytes"));
                    if !is_8_digits(word) {
                        break;
                    }
                    mantissa = mantissa
                        .wrapping_mul(100_000_000)
                        .wrapping_add(parse_8_digits(word));
                    end += 8;
                }
                None => break,
            }
        }
        end = digits(s, end, &mut mantissa);
        after_point = end - fraction;
    }
    let count = int_end - start + after_point;
    if count == 0 || count > 19 || matches!(s.get(end), Some(b'e' | b'E')) {
        return None;
    }
    // Clinger's fast path where it holds (both operands exact, one rounding), else Eisel–Lemire.
    let value = if mantissa <= 1 << 53 {
        mantissa as f64 / POW10_F64[after_point]
    } else {
        decimal_to_f64(mantissa, after_point)
    };
    Some((if negative { -value } else { value }, end))
}

/// Reads the number at the start of `s`: its value and length, or `None` when `s` does not start
/// with one. Exactly `fast_float2::parse_partial::<f64>` (and so exactly std's value).
#[inline]
pub(crate) fn parse_prefix(s: &[u8]) -> Option<(f64, usize)> {
    match parse_simple(s) {
        Some(found) => Some(found),
        None => fast_float2::parse_partial::<f64, _>(s).ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::{parse_prefix, parse_simple, POWER_OF_FIVE_128};

    /// Bits, with every NaN alike.
    fn bits(v: Option<f64>) -> Option<u64> {
        v.map(|v| if v.is_nan() { u64::MAX } else { v.to_bits() })
    }

    /// `text` read as the reader did before (`fast_float2::parse_partial`), alone and followed by
    /// what can follow a number in a row; and where it is read whole, std's value.
    fn agrees(text: &str) -> Result<(), String> {
        let key = |p: Option<(f64, usize)>| p.map(|(v, n)| (bits(Some(v)), n));
        for tail in [
            "", ",", ",1.5", ",,", "x", "e", "e5", "E-3", ".", ". ", " ", "\"", "-1",
        ] {
            let longer = format!("{text}{tail}");
            let new = parse_prefix(longer.as_bytes());
            let before = fast_float2::parse_partial::<f64, _>(longer.as_bytes()).ok();
            if key(new) != key(before) {
                return Err(format!("{longer:?}: new {new:?}, fast-float2 {before:?}"));
            }
        }
        let whole = parse_prefix(text.as_bytes())
            .filter(|&(_, n)| n == text.len())
            .map(|(v, _)| v);
        let before = fast_float2::parse::<f64, _>(text.as_bytes()).ok();
        if bits(whole) != bits(before) {
            return Err(format!("{text:?}: whole {whole:?}, fast-float2 {before:?}"));
        }
        if before.is_some() {
            let std = text.parse::<f64>().ok();
            if bits(std) != bits(whole) {
                return Err(format!("{text:?}: whole {whole:?}, std {std:?}"));
            }
        }
        Ok(())
    }

    /// A fixed-point string of `m / 10^k`.
    fn fixed(negative: bool, m: u64, k: usize) -> String {
        let digits = format!("{m:0>width$}", width = k + 1);
        let (int, frac) = digits.split_at(digits.len() - k);
        let sign = if negative { "-" } else { "" };
        if k == 0 {
            format!("{sign}{int}")
        } else {
            format!("{sign}{int}.{frac}")
        }
    }

    /// A fixed xorshift: the same strings every run.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
    }

    /// The table from first principles: 5^q for q < 0 is 1/5^|q|, whose first 128 significant
    /// bits, rounded up, are the entry (long division bit by bit); 5^0 is 2^127.
    #[test]
    fn powers_of_five_are_the_reciprocals_rounded_up() {
        for (k, &(hi, lo)) in POWER_OF_FIVE_128.iter().rev().enumerate() {
            let divisor = 5u128.pow(k as u32);
            let (mut remainder, mut quotient, mut bits) = (1u128, 0u128, 0);
            while bits < 128 {
                remainder <<= 1;
                let bit = remainder >= divisor;
                if bit {
                    remainder -= divisor;
                }
                if bit || bits > 0 {
                    quotient = (quotient << 1) | u128::from(bit);
                    bits += 1;
                }
            }
            if k == 0 {
                quotient = 1 << 127;
            } else if remainder != 0 {
                quotient += 1;
            }
            assert_eq!(
                (hi, lo),
                ((quotient >> 64) as u64, quotient as u64),
                "5^-{k}"
            );
        }
    }

    #[test]
    fn odd_and_invalid_strings_are_read_as_before() {
        let cases = [
            "",
            "-",
            "+",
            ".",
            "-.",
            "+.",
            "1e5",
            "1E5",
            "1e-5",
            "1e",
            "1e+",
            "-1e-3",
            ".5",
            "-.5",
            "5.",
            "-5.",
            "+1",
            "+1.5",
            "1.2.3",
            "1..2",
            "--1",
            "-+1",
            "0",
            "-0",
            "0.0",
            "-0.0",
            "-0.000000",
            "00000000000000000001.5",
            "0.0000000000000000000001",
            "0.00000000000000000000001",
            "1234567890123456789",
            "12345678901234567890",
            "1234567890.123456789",
            "1234567890.1234567891",
            "0.1234567890123456789",
            "9007199254740992",
            "9007199254740993",
            "9007199254740993.0",
            "9007199254740993.00",
            "9007199254740995.0",
            "4503599627370496.5",
            "4503599627370497.5",
            "4503599627370495.75",
            "18446744073709551615",
            "18446744073709551616",
            "9999999999999999999",
            "9999999999999999999.0",
            "0.9999999999999999999",
            "inf",
            "-inf",
            "infinity",
            "nan",
            "NaN",
            "-nan",
            "+inf",
            "1_0",
            "0x10",
            "1,5",
            "1 ",
            " 1",
            "٣",
            "1\u{0}",
            "\"1\"",
            "1.5e",
            "3.1172505615234374",
            "-8.968679418945312",
            "99856.64203235062",
            "2.2250738585072014e-308",
            "1.7976931348623157e308",
            "0.30000000000000004",
            "0.1",
            "0.2",
            "0.3",
            "123.456",
            "1.00000000000000000",
        ];
        for text in cases {
            agrees(text).unwrap();
        }
    }

    #[test]
    fn random_doubles_printed_every_way_are_read_as_before() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for i in 0..200_000 {
            let x = match i % 4 {
                // Any finite double.
                0 => f64::from_bits(rng.next()),
                // Ride-like magnitudes.
                1 => (rng.next() as f64 / u64::MAX as f64 - 0.5) * 10f64.powi(rng.below(8) as i32),
                2 => (rng.next() >> 11) as f64 / (1u64 << 53) as f64,
                _ => f64::from_bits(rng.next()) * 1e-300,
            };
            if !x.is_finite() {
                continue;
            }
            agrees(&format!("{x}")).unwrap();
            agrees(&format!("{x:?}")).unwrap();
            agrees(&format!("{x:e}")).unwrap();
            let shortest = format!("{x}");
            let zeros = if shortest.contains('.') {
                "000"
            } else {
                ".000"
            };
            agrees(&format!("{shortest}{zeros}")).unwrap();
            for precision in [0, 1, 3, 6, 10, 15, 17, 19, 22, 25] {
                agrees(&format!("{x:.precision$}")).unwrap();
            }
        }
    }

    #[test]
    fn many_digit_strings_are_read_as_before() {
        let mut rng = Rng(0xD1B5_4A32_D192_ED03);
        for _ in 0..300_000 {
            let digits = 1 + rng.below(24) as usize;
            let text: String = (0..digits)
                .map(|_| char::from(b'0' + rng.below(10) as u8))
                .collect();
            let point = rng.below(digits as u64 + 2) as usize;
            let mut s = String::new();
            if rng.below(2) == 0 {
                s.push('-');
            }
            if point <= digits {
                s.push_str(&text[..point]);
                s.push('.');
                s.push_str(&text[point..]);
            } else {
                s.push_str(&text);
            }
            agrees(&s).unwrap();
        }
    }

    /// Strings a step or a few away from where rounding flips: around every power of two (where
    /// the spacing of doubles halves) and around halfway between random neighbours.
    #[test]
    fn strings_next_to_rounding_boundaries_are_read_as_before() {
        // The 19 significant digits of `x` as (mantissa, digits after the point), when that fits.
        let split = |x: f64, significant: usize| -> Option<(u64, usize)> {
            let sci = format!("{x:.*e}", significant - 1);
            let (mantissa, exponent) = sci.split_once('e')?;
            let m: u64 = mantissa.replace('.', "").parse().ok()?;
            let k = significant as i64 - 1 - exponent.parse::<i64>().ok()?;
            (0..=24).contains(&k).then_some((m, k as usize))
        };
        for n in -24..64 {
            let p = 2f64.powi(n);
            for significant in 16..=19 {
                let Some((m, k)) = split(p, significant) else {
                    continue;
                };
                for d in -300i64..=300 {
                    let Some(m) = m.checked_add_signed(d) else {
                        continue;
                    };
                    agrees(&fixed(false, m, k)).unwrap();
                    agrees(&fixed(true, m, k)).unwrap();
                }
            }
        }
        let mut rng = Rng(0x2545_F491_4F6C_DD1D);
        for _ in 0..20_000 {
            let x = (rng.next() >> 11) as f64 / (1u64 << 53) as f64
                * 10f64.powi(rng.below(22) as i32 - 3);
            let next = f64::from_bits(x.to_bits() + 1);
            let (Some((a, k)), Some((b, k2))) = (split(x, 19), split(next, 19)) else {
                continue;
            };
            if k != k2 {
                continue;
            }
            let mid = a / 2 + b / 2 + (a % 2 + b % 2) / 2;
            for d in -3i64..=3 {
                agrees(&fixed(false, mid.saturating_add_signed(d), k)).unwrap();
            }
        }
        // Exact ties above 2^53 written with a fraction (k > 0, mantissa > 2^53).
        for _ in 0..20_000 {
            let a = (1u64 << 52) | (rng.next() >> 12);
            let e = 1 + rng.below(7) as u32;
            let tie = (2 * a + 1) << (e - 1);
            for d in [-1i64, 0, 1] {
                let v = tie.saturating_add_signed(d);
                if let Some(m) = v.checked_mul(10) {
                    agrees(&fixed(false, m, 1)).unwrap();
                }
                if let Some(m) = v.checked_mul(100) {
                    agrees(&fixed(false, m, 2)).unwrap();
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 20_000,
            failure_persistence: None,
            ..proptest::prelude::ProptestConfig::default()
        })]
        #[test]
        fn strings_of_number_characters_are_read_as_before(text in "[-+0-9.eE, x]{0,26}") {
            proptest::prop_assert!(agrees(&text).is_ok(), "{:?}", agrees(&text));
        }
    }

    /// The cells of a simulated ride written as the canonical CSV.
    #[cfg(feature = "sim")]
    fn ride_cells(duration_s: f64) -> Vec<String> {
        let mut cells = Vec::new();
        for name in ["commute_hills", "handlebar_phone"] {
            let scenario = crate::sim::Scenario::named(name).expect("known");
            let ride = crate::sim::simulate(&scenario, 7, duration_s);
            let mut bytes = Vec::new();
            crate::read::write_canonical_csv(&ride.samples, &mut bytes).expect("to memory");
            let text = String::from_utf8(bytes).expect("UTF-8");
            for line in text.lines().skip(1) {
                cells.extend(
                    line.split(',')
                        .filter(|c| !c.is_empty())
                        .map(str::to_string),
                );
            }
        }
        cells
    }

    #[cfg(feature = "sim")]
    #[test]
    fn every_cell_of_a_ride_is_read_as_std_reads_it() {
        let cells = ride_cells(120.0);
        let mut simple = 0usize;
        for cell in &cells {
            let std = cell.parse::<f64>().expect("a number");
            let row = format!("{cell},1.5");
            let (value, length) = parse_prefix(row.as_bytes()).expect("a number");
            assert_eq!(
                (value.to_bits(), length),
                (std.to_bits(), cell.len()),
                "{cell}"
            );
            simple += usize::from(parse_simple(row.as_bytes()).is_some());
        }
        // The written ride's numbers all have the plain shape (no exponent, at most 19 digits).
        assert_eq!(simple, cells.len());
    }

    /// Per-number cost against `fast-float2`:
    /// `cargo test --release --lib -- --ignored number_speed --nocapture`
    /// (`VELOFRAME_RIDE=path.csv` to time a file's cells instead of a simulated ride's).
    #[test]
    #[ignore = "a measurement"]
    fn number_speed() {
        let cells: Vec<String> = match std::env::var("VELOFRAME_RIDE") {
            Ok(path) => std::fs::read_to_string(path)
                .expect("readable")
                .lines()
                .skip(1)
                .flat_map(|l| {
                    l.split(',')
                        .filter(|c| !c.is_empty())
                        .map(str::to_string)
                        .collect::<Vec<_>>()
                })
                .collect(),
            Err(_) => ride_cells(1800.0),
        };
        // The cells in one buffer, each followed by a comma as in a row.
        let mut buffer = Vec::new();
        let mut starts = Vec::new();
        for cell in &cells {
            starts.push(buffer.len());
            buffer.extend_from_slice(cell.as_bytes());
            buffer.push(b',');
        }
        let rows: Vec<&[u8]> = starts.iter().map(|&i| &buffer[i..]).collect();
        let fast_share = cells
            .iter()
            .filter(|c| {
                let (m, point) = (c.replace(['-', '.'], ""), c.find('.'));
                let k = point.map_or(0, |p| c.len() - p - 1);
                m.parse::<u64>().is_ok_and(|m| m <= 1 << 53) && k <= 22
            })
            .count();
        let simple = rows.iter().filter(|r| parse_simple(r).is_some()).count();
        println!(
            "{} cells: {:.1} % mantissa <= 2^53 (one division), {:.1} % on the hand-written path",
            cells.len(),
            100.0 * fast_share as f64 / cells.len() as f64,
            100.0 * simple as f64 / cells.len() as f64
        );
        let time = |f: &dyn Fn(&[u8]) -> f64| {
            let mut best = f64::INFINITY;
            for _ in 0..5 {
                let start = std::time::Instant::now();
                let mut sum = 0.0;
                for r in &rows {
                    sum += f(std::hint::black_box(r));
                }
                std::hint::black_box(sum);
                best = best.min(start.elapsed().as_secs_f64());
            }
            best / rows.len() as f64 * 1e9
        };
        let old = time(&|r| fast_float2::parse_partial::<f64, _>(r).map_or(0.0, |p| p.0));
        let new = time(&|r| parse_prefix(r).map_or(0.0, |p| p.0));
        let std = time(&|r| {
            let end = r.iter().position(|&b| b == b',').unwrap_or(r.len());
            std::str::from_utf8(&r[..end])
                .ok()
                .and_then(|s| s.parse::<f64>().ok())
                .unwrap_or(0.0)
        });
        println!("per number: fast_float2::parse_partial {old:.1} ns, parse_prefix {new:.1} ns, str::parse {std:.1} ns");
    }
}
