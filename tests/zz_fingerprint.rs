//! TEMPORARY (not committed): fingerprints of today's rides, to prove the refactor is bit-identical.
use veloframe::sim::{simulate_with_states, Scenario};
fn fnv(h: &mut u64, x: u64) {
    *h ^= x;
    *h = h.wrapping_mul(0x100000001b3);
}
#[test]
fn fingerprint() {
    let mut out = String::new();
    for name in Scenario::names() {
        for seed in [1u64, 7] {
            let s = Scenario::named(name).unwrap();
            let (ride, states) = simulate_with_states(&s, seed, 200.0);
            let mut h = 0xcbf29ce484222325u64;
            for x in &ride.samples {
                fnv(&mut h, x.time_s.to_bits());
                for v in x.accelerometer_mps2.iter().chain(x.gyroscope_dps.iter()) {
                    fnv(&mut h, v.to_bits());
                }
                fnv(&mut h, x.speed_mps.map_or(1, f64::to_bits));
                fnv(&mut h, x.cadence_rpm.map_or(1, f64::to_bits));
                fnv(&mut h, x.pressure_pa.map_or(1, f64::to_bits));
            }
            let mut sj = String::new();
            for st in &states {
                let one = serde_json::to_string(st).unwrap();
                let cut = one.find(",\"lever_arm_bf_m\"").unwrap_or(one.len() - 1);
                if !sj.is_empty() {
                    sj.push(',');
                } else {
                    sj.push('[');
                }
                sj.push_str(&one[..cut]);
                sj.push('}');
            }
            sj.push(']');
            for b in sj.bytes() {
                fnv(&mut h, b as u64);
            }
            let mut t = serde_json::to_value(&ride.truth).unwrap();
            t.as_object_mut().unwrap().remove("parameters");
            t.as_object_mut().unwrap().remove("variant");
            t.as_object_mut().unwrap().remove("models");
            t.as_object_mut().unwrap().remove("model_draws");
            for b in t.to_string().bytes() {
                fnv(&mut h, b as u64);
            }
            out.push_str(&format!("{name} {seed} {h:016x}\n"));
        }
    }
    let path = "/tmp/sim_fingerprint.txt";
    if let Ok(old) = std::fs::read_to_string(path) {
        assert_eq!(old, out);
        println!("identical");
    } else {
        std::fs::write(path, &out).unwrap();
        println!("written");
    }
}
