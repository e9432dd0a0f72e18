//! Why the 8-DOF car's travel limits have no robust design for the bump's energy when the
//! four road inputs are independent (README, "Robust and constrained design", "Why the
//! 8-DOF travel limits fail"), computed here apart from the design code.
//!
//! The body is rigid: the heights of its four corners are z_s ± w φ ± L θ, three
//! coordinates for four corners, so one combination of the corners, the warp
//! v = (1, −1, −1, 1) over RL, RR, FL, FR, is zero for every body motion. With
//! u_w = vᵀz_u/4 the wheels' warp, r_w = vᵀz_r/4 the road's and f_w = vᵀf/4 the actuators',
//! the four wheel equations combine into one of their own,
//!
//! ```text
//! m_u ü_w + c_s u̇_w + (k_s + k_t) u_w = k_t r_w + σ f_w      (σ = ±1, the actuators' sign)
//! ```
//!
//! which no body, seat or mass parameter enters, and the travels s_i combine into
//! vᵀs/4 = −u_w, so max_i |s_i| ≥ |u_w| and |f_w| ≤ max_i |f_i|. A road of four independent
//! inputs can put all of its energy into r_w; a rigid car cannot follow it, so the warp goes
//! into travel or tyre deflection whatever the controller does. For any controller (causal,
//! nonlinear, with preview or not) whose forces stay within F, by superposition
//! u_w = u_passive + g ⋆ f_w, so at the time T the worst road aims at,
//! max_i |s_i(T)| ≥ |u_w(T)| ≥ P − F ‖g‖₁, P the passive warp's worst-case peak for the
//! energy E and ‖g‖₁ the L1 norm of the impulse response from f_w to u_w.

use nalgebra::{DMatrix, DVector};
use ridegen::control::{GeneralizedPlant, PeakLimit, RobustOptions, Vertex, robust_state_feedback};
use ridegen::mechanics::Derivation;
use ridegen::sim::ScenarioSettings;
use std::path::Path;

use crate::support::harness::with_parameter;

const SPEC: &str = "specs/full_car_8dof_seat.toml";
const CORNERS: [&str; 4] = ["RL", "RR", "FL", "FR"];
/// The warp over RL, RR, FL, FR: the corners' combination no rigid-body motion reaches.
const WARP: [f64; 4] = [1.0, -1.0, -1.0, 1.0];

fn load(text: &str) -> (ridegen::spec::Spec, Derivation) {
    let spec = ridegen::spec::from_str(Path::new(SPEC), text).unwrap_or_else(|e| panic!("{e}"));
    let d = Derivation::from_spec(&spec).unwrap();
    (spec, d)
}

fn parameter(spec: &ridegen::spec::Spec, name: &str) -> f64 {
    *spec
        .file
        .parameters
        .iter()
        .find(|(k, _)| k.get_ref() == name)
        .unwrap_or_else(|| panic!("no parameter `{name}`"))
        .1
        .value
        .get_ref()
}

fn index(names: &[String], name: &str) -> usize {
    names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no `{name}` in {names:?}"))
}

/// The wheel parameters (m_u, c_s, k_s, k_t) of the spec.
fn wheel(spec: &ridegen::spec::Spec) -> (f64, f64, f64, f64) {
    let p = |n| parameter(spec, n);
    (p("m_u"), p("c_s"), p("k_s"), p("k_t"))
}

/// The derived model's warp rows are the one-degree-of-freedom system of the module docs, at
/// the nominal car and at the heavy corner of the load box (the same rows: no body or seat
/// parameter enters), and no body coordinate reaches the warp of the travels.
#[test]
fn the_8dof_cars_warp_is_a_wheel_mode_of_its_own() {
    let base = std::fs::read_to_string(SPEC).unwrap();
    let heavy = with_parameter(&with_parameter(&base, "m_s", 1750.0), "m_seat", 120.0);
    for text in [base, heavy] {
        let (spec, d) = load(&text);
        let (m_u, c_s, k_s, k_t) = wheel(&spec);
        let ss = &d.state_space;
        let (n, nq) = (ss.a.nrows(), ss.a.nrows() / 2);
        // p: the row vector with u_w = p x; p_dot: with u̇_w = p_dot x.
        let (mut p, mut p_dot) = (DVector::zeros(n), DVector::zeros(n));
        let (mut road, mut force) = (DVector::zeros(ss.e.ncols()), DVector::zeros(ss.b.ncols()));
        let mut acceleration = DVector::zeros(n);
        let (mut by_road, mut by_force) =
            (DVector::zeros(ss.e.ncols()), DVector::zeros(ss.b.ncols()));
        let mut travel = DVector::zeros(ss.performance.c.ncols());
        for (corner, v) in CORNERS.iter().zip(WARP) {
            let q = index(&ss.state_names, &format!("z_u_{corner}"));
            p[q] += v / 4.0;
            p_dot[nq + q] += v / 4.0;
            road[index(&ss.disturbance_names, &format!("zr_{corner}"))] += v / 4.0;
            force[index(&ss.control_names, &format!("f_{corner}"))] += v / 4.0;
            // The wheel's acceleration row: ẍ of z_u is the state z_u_dot's derivative.
            acceleration += ss.a.row(nq + q).transpose() * (v / 4.0);
            by_road += ss.e.row(nq + q).transpose() * (v / 4.0);
            by_force += ss.b.row(nq + q).transpose() * (v / 4.0);
            let row = index(&ss.performance.names, &format!("travel_{corner}"));
            travel += ss.performance.c.row(row).transpose() * (v / 4.0);
        }
        // The derivation's arithmetic is exact up to rounding of entries of order k_t/m_u.
        let tolerance = 1e-9 * ss.a.amax();
        let expected = &p * (-(k_s + k_t) / m_u) + &p_dot * (-c_s / m_u);
        assert!(
            (&acceleration - &expected).amax() <= tolerance,
            "the warp's acceleration row\n{acceleration}\nexpected\n{expected}"
        );
        assert!(
            (&by_road - &road * (k_t / m_u)).amax() <= tolerance,
            "{by_road}"
        );
        let sigma = by_force.dot(&force).signum();
        assert!(
            (&by_force - &force * (sigma / m_u)).amax() <= 1e-9 / m_u,
            "{by_force}"
        );
        // The travels' warp is −u_w: the body's coordinates cancel.
        let expected_travel = -p.rows(0, travel.len()).into_owned();
        assert!((&travel - &expected_travel).amax() <= 1e-12, "{travel}");
    }
}

/// The bump's energy E on the first-order road ż_r = −a z_r + w under each wheel (as
/// `energy_from = "bump"` with `road = "velocity"` defines it), from the simulator's own
/// bump heights: w_k = (z_{k+1} − e^{−ah} z_k)/g, E = Σ |w_k|² h over the four wheels.
fn bump_energy(spec: &ridegen::spec::Spec, d: &Derivation, a: f64) -> f64 {
    let settings = ScenarioSettings::from_spec(spec, &d.model).unwrap();
    let passive = ridegen::sim::run(d, &settings, &[]).unwrap();
    let r = &passive.loops[0].response;
    let h = r.time[1] - r.time[0];
    let (phi, g) = ((-a * h).exp(), (1.0 - (-a * h).exp()) / a);
    (0..d.state_space.disturbance_names.len())
        .map(|j| {
            let heights: Vec<f64> = r.w.column(j).iter().copied().collect();
            heights
                .windows(2)
                .map(|z| ((z[1] - phi * z[0]) / g).powi(2) * h)
                .sum::<f64>()
        })
        .sum()
}

/// The warp system x = [r_w, u_w, u̇_w] driven by the worst direction of w, w = (v/2) w̃ with
/// ∫w̃² = E (so vᵀw/4 = w̃/2), and by f_w: (A, B_w, B_f).
fn warp_system(
    (m_u, c_s, k_s, k_t): (f64, f64, f64, f64),
    a: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    #[rustfmt::skip]
    let am = DMatrix::from_row_slice(3, 3, &[
        -a, 0.0, 0.0,
        0.0, 0.0, 1.0,
        k_t / m_u, -(k_s + k_t) / m_u, -c_s / m_u,
    ]);
    let bw = DMatrix::from_column_slice(3, 1, &[0.5, 0.0, 0.0]);
    let bf = DMatrix::from_column_slice(3, 1, &[0.0, 0.0, 1.0 / m_u]);
    (am, bw, bf)
}

/// The controllability Gramian by the Kronecker form (3 states), apart from the library.
fn gramian(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let identity = DMatrix::<f64>::identity(n, n);
    let op = identity.kronecker(a) + a.kronecker(&identity);
    let q = b * b.transpose();
    let rhs = DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let w = op.lu().solve(&rhs).unwrap();
    DMatrix::from_column_slice(n, n, w.as_slice())
}

/// ∫|g| of the impulse response u_w of f_w, by the exact discretization at step h over 5 s
/// (the wheel's modes decay as e^{−c_s t/2m_u}: e^{−62} by then).
fn l1_norm(a: &DMatrix<f64>, bf: &DMatrix<f64>, h: f64) -> f64 {
    let step = (a * h).exp();
    let mut x: DVector<f64> = bf.column(0).into_owned();
    let mut sum = 0.0;
    for _ in 0..(5.0 / h) as usize {
        sum += x[1].abs() * h;
        x = &step * x;
    }
    sum
}

/// No controller keeps the issue's limits on four independent road inputs of the bump's
/// energy: the lower bound of the module docs, max |s_i| ≥ P − F‖g‖₁, at the README's cut-offs.
/// At n₀ = 0.02 cycles/m, 3 kN leave at least 0.45 m of travel and 0.12 m needs more than
/// 20 kN per actuator; at n₀ = 0.1 (which the last session took to rule the warp out) 3 kN
/// still leave more than 0.18 m. The bound holds at every vertex of the load box (the warp
/// has no body or seat parameter, see above) and in every fault mode (a failed actuator only
/// lowers the reachable |f_w|, to 3F/4).
#[test]
fn no_controller_keeps_0_12_m_with_3_kn_against_the_warp_of_the_bumps_energy() {
    let text = std::fs::read_to_string(SPEC).unwrap();
    let (spec, d) = load(&text);
    let speed = ScenarioSettings::from_spec(&spec, &d.model).unwrap().speed;
    let (travel, force) = (0.12, 3000.0);
    // (n₀, least travel with 3 kN, least force for 0.12 m): the bound's values with margin.
    for (n0, least_travel, least_force) in [(0.02, 0.45, 20e3), (0.1, 0.18, 6e3)] {
        let a = 2.0 * std::f64::consts::PI * n0 * speed;
        let energy = bump_energy(&spec, &d, a);
        let (am, bw, bf) = warp_system(wheel(&spec), a);
        let passive = (energy * gramian(&am, &bw)[(1, 1)]).sqrt();
        // Two steps agree to 1e-4: the Riemann sum has converged far below the margins.
        let (l1, l1_fine) = (l1_norm(&am, &bf, 2e-5), l1_norm(&am, &bf, 1e-5));
        assert!((l1 - l1_fine).abs() <= 1e-4 * l1_fine, "{l1} {l1_fine}");
        let g = l1_fine * (1.0 + 1e-3);
        let bound = passive - force * g;
        let needed = (passive - travel) / g;
        assert!(
            bound > least_travel && needed > least_force,
            "n₀ = {n0}: E = {energy}, passive warp {passive} m, ‖g‖₁ = {g:e} m/N: with 3 kN \
             at least {bound} m, for 0.12 m at least {needed} N"
        );
    }
}

/// The design's own LMIs on the warp alone (three states) already refuse the limits the full
/// car's solves refused: the warp is the compression of the full car's LMIs onto the warp
/// coordinates (its rows are a subsystem of their own, above), so its infeasibility is that
/// of the full car's. At n₀ = 0.02 the least travel within 3 kN is about 0.50 m (the 0.2 …
/// 0.6 m sweep of the README had no design) and within 24 kN about 0.40 m; a travel limit
/// above the passive warp's peak is met (K = 0 meets it).
#[test]
fn the_warp_alone_refuses_the_travel_limits_the_full_car_refused() {
    let text = std::fs::read_to_string(SPEC).unwrap();
    let (spec, d) = load(&text);
    let speed = ScenarioSettings::from_spec(&spec, &d.model).unwrap().speed;
    let a = 2.0 * std::f64::consts::PI * 0.02 * speed;
    // Over four independent inputs; the warp system's input w̃ carries it all.
    let energy = bump_energy(&spec, &d, a);
    let (am, bw, bf) = warp_system(wheel(&spec), a);
    let passive = (energy * gramian(&am, &bw)[(1, 1)]).sqrt();
    let design = |travel: f64, force: f64| {
        let c = DMatrix::from_row_slice(1, 3, &[0.0, 1.0, 0.0]);
        let plant = GeneralizedPlant::new(
            am.clone(),
            bw.clone(),
            bf.clone(),
            c.clone(),
            DMatrix::zeros(1, 1),
            DMatrix::from_element(1, 1, 1e-5),
        )
        .unwrap();
        let vertex = Vertex {
            name: "warp".into(),
            plant,
            peaks: vec![
                PeakLimit {
                    name: "warp travel".into(),
                    c,
                    d: DMatrix::zeros(1, 1),
                    limit: travel,
                },
                PeakLimit {
                    name: "warp force".into(),
                    c: DMatrix::zeros(1, 3),
                    d: DMatrix::from_element(1, 1, 1.0),
                    limit: force,
                },
            ],
        };
        robust_state_feedback(
            &[vertex],
            &RobustOptions {
                disturbance_energy: Some(energy),
                ..RobustOptions::default()
            },
        )
    };
    for (travel, force) in [(0.12, 3e3), (0.45, 3e3), (0.12, 24e3), (0.35, 24e3)] {
        let outcome = design(travel, force);
        assert!(
            outcome.is_err(),
            "{travel} m, {force} N: a design {:?}",
            outcome.map(|d| d.gamma)
        );
    }
    let above = design(passive * 1.05, 3e3).unwrap_or_else(|e| panic!("{e}"));
    assert!(above.vertices[0].peaks[0].worst_peak <= passive * 1.05);
}

/// The 8-DOF spec with a `[synthesis.robust]` on the velocity road (n₀ = 0.02) and `extra`
/// lines in that section.
fn robust_text(extra: &str) -> String {
    let base = std::fs::read_to_string(SPEC).unwrap();
    format!(
        "{base}\n[synthesis.robust]\nenergy_from = \"bump\"\nroad = \"velocity\"\n\
         cutoff_wavenumber = 0.02\n{extra}\n"
    )
}

/// The `[[synthesis.robust.limits]]` of every corner: its suspension travel within `travel`
/// (m) and its actuator's force within `force` (N).
fn corner_limits(travel: f64, force: f64) -> String {
    let mut text = String::new();
    for c in CORNERS {
        text.push_str(&format!(
            "\n[[synthesis.robust.limits]]\ntravel = \"suspension {c}\"\nlimit = {travel}\n"
        ));
    }
    for c in CORNERS {
        text.push_str(&format!(
            "\n[[synthesis.robust.limits]]\ncontrol = \"f_{c}\"\nlimit = {force}\n"
        ));
    }
    text
}

/// `shared_inputs` of each axle: the robust plant's w is one input per axle, driving both of
/// its wheels' road filters alike, so the warp gets no input (the warp rows of B₁ are 0),
/// and the plant is the four-input one with its columns summed per axle.
#[test]
fn shared_inputs_give_each_axle_one_road_input_and_the_warp_none() {
    use ridegen::synthesis::robust_plant_at;
    let shared = "shared_inputs = [[\"zr_RL\", \"zr_RR\"], [\"zr_FL\", \"zr_FR\"]]";
    let (_, d4) = load(&robust_text(""));
    let (_, d2) = load(&robust_text(shared));
    let a = 2.0 * std::f64::consts::PI * 0.02 * 5.0;
    let (four, _) = robust_plant_at(&d4, &d4, &[], Some(a)).unwrap();
    let (two, _) = robust_plant_at(&d2, &d2, &[], Some(a)).unwrap();
    assert_eq!((four.ndisturbances(), two.ndisturbances()), (4, 2));
    let names = &d4.state_space.disturbance_names;
    let column = |name: &str| four.b1().column(index(names, name)).into_owned();
    assert_eq!(two.b1().column(0), column("zr_RL") + column("zr_RR"));
    assert_eq!(two.b1().column(1), column("zr_FL") + column("zr_FR"));
    assert_eq!(two.a(), four.a());
    // The road filters' states (after the model's 16) take w; their warp combination none.
    let n = d2.state_space.a.nrows();
    let warp_of_inputs: DVector<f64> = CORNERS
        .iter()
        .zip(WARP)
        .map(|(c, v)| {
            two.b1()
                .row(n + index(names, &format!("zr_{c}")))
                .transpose()
                * v
        })
        .sum();
    assert_eq!(warp_of_inputs.amax(), 0.0);
}

/// `shared_inputs` mistakes are errors at the offending value: a group of one, a name that
/// is no disturbance, a disturbance in two groups; and a group that the bump does not drive
/// alike (a front and a rear wheel: the bump reaches them at different times) is an error of
/// the design located at that group.
#[test]
fn shared_inputs_errors_are_located() {
    for (extra, message) in [
        ("shared_inputs = [[\"zr_RL\"]]", "expected two or more"),
        (
            "shared_inputs = [[\"zr_RL\", \"zr_XX\"]]",
            "is not a disturbance",
        ),
        (
            "shared_inputs = [[\"zr_RL\", \"zr_RR\"], [\"zr_RR\", \"zr_FR\"]]",
            "twice",
        ),
    ] {
        let text = robust_text(extra);
        let line = text.lines().position(|l| l == extra).unwrap() + 1;
        let e = ridegen::spec::from_str(Path::new("car.toml"), &text)
            .err()
            .unwrap_or_else(|| panic!("`{extra}` is accepted"))
            .to_string();
        assert!(
            e.contains(message)
                && e.contains("expected")
                && e.lines()
                    .any(|l| l.starts_with(&format!("car.toml:{line}:"))),
            "`{extra}` (line {line}): {e}"
        );
    }
    let extra = "shared_inputs = [[\"zr_RR\", \"zr_FR\"], [\"zr_RL\", \"zr_FL\"]]";
    let text = robust_text(extra);
    let (spec, d) = load(&text);
    let e = ridegen::synthesis::robust_design(&spec, &d).unwrap_err();
    assert!(e.is_input_error(), "{e}");
    let message = e.to_string();
    assert!(
        message.contains("not an input the design has") && message.contains("expected"),
        "{message}"
    );
    let location = d.synthesis.locations.of(&e.blames().unwrap()).unwrap();
    let line = text.lines().position(|l| l == extra).unwrap() + 1;
    // The design's first input is zr_RL's (its inputs follow the disturbances' order): the
    // spec's second group, whose `[` the error points at.
    let column = extra.find("[\"zr_RL\"").unwrap() + 1;
    assert!(
        location.to_string().ends_with(&format!(":{line}:{column}")),
        "{location}"
    );
}

/// The travel limit of the axle-input design below, m: feasible within 3 kN per wheel on the
/// bump's energy, above where the README's trade-off breaks (the passive car's worst cases
/// on axle inputs are 0.29 … 0.37 m, so the gain has to work for it).
const AXLE_TRAVEL: f64 = 0.30;

/// With one road input per axle (`shared_inputs`), the nominal car has a design within 3 kN
/// per wheel actuator and the travels within [`AXLE_TRAVEL`]: each promise recomputed here.
/// The energy is half the four-input one (the bump is the same under both wheels of an
/// axle, and one input drives both); the vertex norm is `hinf_norm` of the closed loop of
/// the four-input plant with its columns summed per axle; the travels and forces are
/// simulated on the bump's filter input, computed here from the simulator's heights.
#[test]
fn the_8dof_cars_design_on_axle_inputs_keeps_its_limits() {
    use ridegen::synthesis::robust_plant_at;
    let extra = format!(
        "shared_inputs = [[\"zr_RL\", \"zr_RR\"], [\"zr_FL\", \"zr_FR\"]]\n{}",
        corner_limits(AXLE_TRAVEL, 3000.0)
    );
    let (spec, d) = load(&robust_text(&extra));
    let result = ridegen::synthesis::robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    let settings = ScenarioSettings::from_spec(&spec, &d.model).unwrap();
    let a = 2.0 * std::f64::consts::PI * 0.02 * settings.speed;
    let four = bump_energy(&spec, &d, a);
    assert!(
        (result.energy - four / 2.0).abs() <= 1e-9 * four,
        "{} against {four}/2",
        result.energy
    );

    let (_, d4) = load(&robust_text(""));
    let (p4, _) = robust_plant_at(&d4, &d4, &[], Some(a)).unwrap();
    let names = &d.state_space.disturbance_names;
    let column = |name: &str| p4.b1().column(index(names, name)).into_owned();
    let b1 = DMatrix::from_columns(&[
        column("zr_RL") + column("zr_RR"),
        column("zr_FL") + column("zr_FR"),
    ]);
    let plant = GeneralizedPlant::new(
        p4.a().clone(),
        b1,
        p4.b2().clone(),
        p4.c1().clone(),
        DMatrix::zeros(p4.nperformance(), 2),
        p4.d12().clone(),
    )
    .unwrap();
    let k = &result.design.k;
    let cl = plant.closed_loop(k).unwrap();
    let norm = ridegen::control::hinf_norm(&cl).unwrap().value;
    let report = &result.vertices[0];
    assert!(norm <= result.design.gamma && (norm - report.closed_loop_norm).abs() <= 1e-6 * norm);

    // The bump's filter input per axle (its left wheel's heights: the right's are the same).
    let passive = ridegen::sim::run(&d, &settings, &[]).unwrap();
    let r = &passive.loops[0].response;
    let h = r.time[1] - r.time[0];
    let (phi, g) = ((-a * h).exp(), (1.0 - (-a * h).exp()) / a);
    let input = |name: &str| -> Vec<f64> {
        let z: Vec<f64> = r.w.column(index(names, name)).iter().copied().collect();
        let mut w: Vec<f64> = z.windows(2).map(|z| (z[1] - phi * z[0]) / g).collect();
        w.push(0.0);
        w
    };
    let (rear, front) = (input("zr_RL"), input("zr_FL"));
    // The same profile at the same distance behind the front axle: equal to rounding.
    for (left, right) in [(&rear, input("zr_RR")), (&front, input("zr_FR"))] {
        let scale = left.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            left.iter()
                .zip(&right)
                .all(|(l, r)| (l - r).abs() <= 1e-12 * scale)
        );
    }
    let (step, gamma) = ridegen::sim::discretize(cl.a(), cl.b(), h).unwrap();
    let n = plant.nstates();
    let ss = &d.state_space;
    let mut rows: Vec<DMatrix<f64>> = CORNERS
        .iter()
        .map(|c| {
            let mut row = DMatrix::zeros(1, n);
            let i = index(&ss.performance.names, &format!("travel_{c}"));
            row.columns_mut(0, ss.a.nrows())
                .copy_from(&ss.performance.c.row(i));
            row
        })
        .collect();
    rows.extend(CORNERS.iter().map(|c| {
        k.rows(index(&ss.control_names, &format!("f_{c}")), 1)
            .into_owned()
    }));
    let mut x = DVector::zeros(n);
    let mut peaks = vec![0.0f64; rows.len()];
    for (wr, wf) in rear.iter().zip(&front) {
        for (peak, row) in peaks.iter_mut().zip(&rows) {
            *peak = peak.max((row * &x)[(0, 0)].abs());
        }
        x = &step * x + &gamma * DVector::from_column_slice(&[*wr, *wf]);
    }
    for (limit, simulated) in report.limits.iter().zip(&peaks) {
        assert!(
            *simulated <= limit.guaranteed * (1.0 + 1e-6) && limit.guaranteed <= limit.limit,
            "{}: simulated {simulated}, guaranteed {}, limit {}",
            limit.name,
            limit.guaranteed,
            limit.limit
        );
        let reported = limit.bump_peak.unwrap();
        assert!(
            (simulated - reported).abs() <= 1e-6 * simulated.max(1e-12),
            "{}: {simulated} here, {reported} reported",
            limit.name
        );
    }
}

/// The robust section the README's trade-off documents (`docs/full_car_8dof_seat_robust.toml`,
/// appended to the 8-DOF spec) loads with the settings it says: the velocity road at
/// n₀ = 0.02, one input per axle, W_k on the seat, the four travels at 0.30 m and the four
/// forces at 3 kN, the design the suite's axle-input test solves without W_k; and its
/// commented-out load box and fault modes are valid keys too (20 vertices once uncommented).
#[test]
fn the_documented_robust_section_loads_as_described() {
    let section = std::fs::read_to_string("docs/full_car_8dof_seat_robust.toml").unwrap();
    let base = std::fs::read_to_string(SPEC).unwrap();
    let (_, d) = load(&format!("{base}\n{section}"));
    let robust = d.synthesis.robust.as_ref().expect("a [synthesis.robust]");
    assert_eq!(robust.road_cutoff, Some(0.02));
    assert_eq!(
        robust.shared_inputs,
        [["zr_RL", "zr_RR"], ["zr_FL", "zr_FR"]].map(|g| g.map(String::from).to_vec())
    );
    assert_eq!(robust.wk, ["seat_acc"]);
    let limits: Vec<String> = robust
        .limits
        .iter()
        .map(|l| format!("{} {}", l.target, l.limit))
        .collect();
    let mut expected: Vec<String> = CORNERS
        .iter()
        .map(|c| format!("travel of suspension {c} {AXLE_TRAVEL}"))
        .collect();
    expected.extend(CORNERS.iter().map(|c| format!("control f_{c} 3000")));
    assert_eq!(limits, expected);
    assert!(robust.parameters.is_empty() && robust.faults.is_none());

    // Uncommented, the box and the fault modes: two ranges around the nominal masses, and
    // each wheel actuator failing alone.
    let uncommented: String = section
        .lines()
        .map(|line| match line.strip_prefix("# ") {
            Some(key)
                if key.starts_with('[')
                    || key.split_once(" = ").is_some_and(|(k, _)| {
                        k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                    }) =>
            {
                key
            }
            _ => line,
        })
        .map(|line| format!("{line}\n"))
        .collect();
    assert_ne!(uncommented, section);
    let (_, d) = load(&format!("{base}\n{uncommented}"));
    let robust = d.synthesis.robust.as_ref().unwrap();
    assert_eq!(
        robust.parameters,
        [
            ("m_s".to_string(), 1260.0, 1750.0),
            ("m_seat".to_string(), 60.0, 120.0)
        ]
    );
    let faults = robust.faults.as_ref().expect("fault modes");
    assert_eq!(faults.may_fail, CORNERS.map(|c| format!("f_{c}")));
    assert_eq!((faults.effectiveness, faults.at_once), (0.0, 1));
}

/// The issue's load box × any one wheel actuator failed (20 vertices) on the road height, one
/// input per axle, the four travels at 0.35 m and the four forces at 3 kN: decided by phase 1
/// of the design (the limits' LMIs without the H∞ level) — together the limits hold only
/// raised by about 1 % — instead of a γ* solve that stalled towards a certificate for minutes
/// and contradicted itself (README, "On the road height"). The factor agrees to 7 digits
/// between OpenBLAS's kernels; the band is wide against that and narrow against what it says.
#[test]
fn the_box_with_any_one_actuator_failed_holds_the_limits_only_raised_together() {
    let base = std::fs::read_to_string(SPEC).unwrap();
    let text = format!(
        "{base}\n[synthesis.robust]\nenergy_from = \"bump\"\n\
         shared_inputs = [[\"zr_RL\", \"zr_RR\"], [\"zr_FL\", \"zr_FR\"]]\n\
         [synthesis.robust.parameters]\nm_s = [1260, 1750]\nm_seat = [60, 120]\n\
         [synthesis.robust.faults]\nmay_fail = [\"f_RL\", \"f_RR\", \"f_FL\", \"f_FR\"]\n\
         effectiveness = 0\nat_once = 1\n{}",
        corner_limits(0.35, 3000.0)
    );
    let (spec, d) = load(&text);
    let Err(e) = ridegen::synthesis::robust_design(&spec, &d) else {
        panic!("a design for limits phase 1 refuses");
    };
    let e = e.to_string();
    let factor: f64 = e
        .split("together they hold only raised by a factor ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{e}"));
    assert!((1.005..1.015).contains(&factor), "{e}");
    assert!(e.contains("‖K‖₂ ≤ 1e5"), "{e}");
}
