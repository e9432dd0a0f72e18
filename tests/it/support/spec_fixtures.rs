//! Spec texts the tests derive from the committed specs.
#![allow(dead_code)]

/// A spec text without its declarations for `simulate` (every `role`, every `road` and the
/// `[[metrics]]` tables): what the name rules are left to decide.
pub fn without_declarations(text: &str) -> String {
    let mut kept = String::new();
    let mut in_metrics = false;
    for line in text.lines() {
        if line.starts_with('[') {
            in_metrics = line.trim() == "[[metrics]]";
        }
        if in_metrics || line.starts_with("role = ") || line.starts_with("road = ") {
            continue;
        }
        kept.push_str(line);
        kept.push('\n');
    }
    kept
}

/// `specs/quarter_car.toml` without its `[synthesis]` section (its last), for tests that
/// write their own synthesis settings or need a spec without any.
pub fn quarter_car_without_synthesis() -> String {
    let text = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let at = text
        .find("\n[synthesis]")
        .expect("specs/quarter_car.toml has a [synthesis] section");
    let rest = &text[at + 1..];
    assert!(
        !rest
            .lines()
            .skip(1)
            .any(|l| l.starts_with('[') && !l.trim_start_matches('[').starts_with("synthesis")),
        "[synthesis] is the last section of specs/quarter_car.toml"
    );
    format!("{}\n", text[..at].trim_end())
}

/// `specs/quarter_car.toml` with every free-text field (the model's description, and the unit
/// and description of every parameter, coordinate, input and output) replaced by `texts` in
/// turn. Its `[[metrics]]` and road declarations are dropped: they need the units it declares
/// (W_k of a coordinate in m, road heights in m), which become these texts; so is its
/// `[synthesis.robust]`, whose energy bound is the bump's (on those road inputs).
pub fn quarter_car_with_texts<S: AsRef<str>>(texts: &[S]) -> String {
    let mut table: toml::Table = std::fs::read_to_string("specs/quarter_car.toml")
        .unwrap()
        .parse()
        .unwrap();
    table.remove("metrics");
    // Its robust design takes its energy bound from the bump, which needs the road
    // declarations removed below; hostile text is not about the robust design.
    if let Some(synthesis) = table.get_mut("synthesis").and_then(|s| s.as_table_mut()) {
        synthesis.remove("robust");
    }
    let mut next = {
        let mut i = 0;
        move || {
            i += 1;
            toml::Value::String(texts[(i - 1) % texts.len()].as_ref().to_string())
        }
    };
    table["model"]
        .as_table_mut()
        .unwrap()
        .insert("description".into(), next());
    for (_, p) in table["parameters"].as_table_mut().unwrap().iter_mut() {
        let p = p.as_table_mut().unwrap();
        p.insert("unit".into(), next());
        p.insert("description".into(), next());
    }
    for list in [
        "coordinates",
        "controls",
        "disturbances",
        "performance_outputs",
        "measured_outputs",
    ] {
        for v in table[list].as_array_mut().unwrap() {
            let v = v.as_table_mut().unwrap();
            v.remove("road");
            v.insert("unit".into(), next());
            v.insert("description".into(), next());
        }
    }
    toml::to_string(&table).unwrap()
}

/// A pendulum (a rod of length `l`, mass `m` at its end, angle `th` from the downward
/// vertical) with a damped joint, driven by a control torque `u` and a disturbance torque
/// `tau_d`: nothing in it is a road. The joint damper is critically damped about the hanging
/// equilibrium: I θ̈ + c θ̇ + m g l θ = τ with I = m l² = 1 kg m², m g l = 9.81 N m/rad and
/// c = 2 √(9.81) N m s/rad. It declares no roles; see [`pendulum_declared`].
pub fn pendulum() -> String {
    r#"[model]
name = "pendulum"

[parameters]
m = { value = 1.0, unit = "kg", positive = true }
l = { value = 1.0, unit = "m", positive = true }
g = { value = 9.81, unit = "m/s^2", positive = true }
c = { value = 6.264183905346329, unit = "N m s/rad", positive = true }

[[coordinates]]
name = "th"
unit = "rad"

[[controls]]
name = "u"
unit = "N m"

[[disturbances]]
name = "tau_d"
unit = "N m"

[[masses]]
mass = "m"
position = "l*sin(th)"

[[masses]]
mass = "m"
position = "-l*cos(th)"

[[gravity]]
mass = "m"
height = "-l*cos(th)"

[[dampers]]
name = "joint"
damping = "c"
extension = "th"

[[actuators]]
force = "u + tau_d"
along = "th"
"#
    .to_string()
}

/// [`pendulum`] with what `simulate` needs declared: a step of the disturbance torque and the
/// metrics to report.
pub fn pendulum_declared() -> String {
    pendulum()
        + r#"
[simulation]
scenario = "step"
step = { tau_d = 0.5 }
duration = 5.0

[[metrics]]
name = "peak angular acceleration"
kind = "peak_acceleration"
of = "th"

[[metrics]]
name = "peak joint angle"
kind = "peak_travel"
of = "joint"

[[metrics]]
name = "RMS control torque"
kind = "rms_control"
of = "u"
"#
}

/// The line and column (1-based, as errors print them) of the first occurrence of `needle`.
pub fn line_column(text: &str, needle: &str) -> String {
    line_column_at(text, text.find(needle).unwrap())
}

/// The line and column (1-based) of byte `at`.
pub fn line_column_at(text: &str, at: usize) -> String {
    let line = text[..at].matches('\n').count() + 1;
    let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    format!("{line}:{column}")
}
