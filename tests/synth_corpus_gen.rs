pub fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random quarter car: `specs/quarter_car.toml` with its parameters drawn from realistic
/// ranges and a random `[synthesis]`.
pub fn random_quarter_car(seed: u64) -> String {
    let mut r = lcg(seed);
    let mut between = |lo: f64, hi: f64| lo * (hi / lo).powf(r());
    let (ms, mu) = (between(200.0, 600.0), between(25.0, 70.0));
    let (ks, cs) = (between(1e4, 6e4), between(500.0, 5000.0));
    let kt = between(1.2e5, 3e5);
    let ct = if between(1.0, 2.0) < 1.5 {
        0.0
    } else {
        between(10.0, 500.0)
    };
    let weight = between(1e-4, 1e-2);
    let (n1, n2) = (between(1e-3, 0.1), between(1e-3, 0.1));
    let tyre = if between(1.0, 2.0) < 1.5 {
        0.0
    } else {
        between(1.0, 100.0)
    };
    let spec = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let mut out = String::new();
    for line in spec.lines() {
        let name = line.split('=').next().unwrap_or("").trim();
        let value = match name {
            "m_s" => Some(ms),
            "m_u" => Some(mu),
            "k_s" => Some(ks),
            "c_s" => Some(cs),
            "k_t" => Some(kt),
            "c_t" => Some(ct),
            _ => None,
        };
        match value {
            Some(v) if line.contains("value =") => {
                let start = line.find("value =").unwrap() + "value =".len();
                let end = start + line[start..].find(',').unwrap();
                out.push_str(&format!("{} {v:e}{}\n", &line[..start], &line[end..]));
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out.push_str(&format!(
        "\n[synthesis]\n[synthesis.output_weights]\ntyre_defl = {tyre:e}\n\
         [synthesis.control_weights]\nf = {weight:e}\n\
         [synthesis.sensor_noise]\nsusp_defl = {n1:e}\nbody_vel = {n2:e}\n"
    ));
    out
}
