//! The robust state feedback of `[synthesis.robust]` as a controller of the model itself: what
//! `generate` exports, `build` simulates and the designs record holds.
//!
//! The robust gain K ([`super::robust`]) acts on the states of the *augmented* plant: the
//! model's x, then the states x_f of the frequency weights' filters. Those filters are not part
//! of the vehicle, so a controller that feeds them back must run them itself.
//!
//! * **No filter states** (no `wk`, no `actuator_bandwidth`): the controller is u = K x
//!   ([`Controller::StateFeedback`]).
//! * **W_k filters** (`wk`): the filter of a weighted output z_j is driven, in the design, by
//!   its row of the plant, v = c_j x + d_j u (weighted as in the design's z). The controller
//!   computes that row from the model's states and its own command, u = K_x x + K_f x_f, so
//!   the feedthrough d_j u is resolved into the controller's matrices.
//! * **Actuator bandwidths** (`actuator_bandwidth`): the design's actuator state is the force
//!   f_k the model receives, ḟ_k = ω (u_k − f_k), with u_k = K [x; x_f] the command. The
//!   exported controller keeps this first-order model among its states and outputs, for that
//!   control, the force f_k — so that the model in closed loop with it is exactly the design's
//!   closed loop. The command is ḟ_k/ω + f_k, i.e. from the controller's own ẋc; on an actuator
//!   of that bandwidth, send the command instead.
//!
//! With the filters' state xc = x_f and the augmented plant's blocks (m: model, c: filters)
//! A' = [A 0; A_cm A_cc], B₂' = [B₂_m; B₂_c], the controller is the dynamic state feedback
//!
//! ```text
//! ẋc = (A_cc + B₂_c K_c) xc + (A_cm + B₂_c K_x) x,
//! u  = K_c xc + K_x x          (rows of controls without a bandwidth),
//! u_k = f_k                     (a control with one: its actuator state),
//! ```
//!
//! ([`Controller::DynamicStateFeedback`]). Its filters are built on the **nominal** plant (the
//! spec's parameter values, no actuator failed): at a corner of the box the controller still
//! computes c_j x + d_j u with the nominal row, so there its closed loop is not exactly the
//! design's vertex (whose filter sees that vertex's z_j). Without W_k filters the two agree at
//! every vertex, since an actuator model does not depend on the parameters.

use super::robust::{RobustError, RobustSynthesis, nominal_robust_plant};
use crate::control::Controller;
#[cfg(test)]
use crate::control::robust::RobustDesign;
use crate::mechanics::Derivation;

/// The exported controller of the robust design `result` of `nominal`'s
/// `[synthesis.robust]` (module docs). A design on `road = "velocity"` has a gain that does
/// not use the road filter's states (the road heights under the wheels, which no sensor
/// measures; `control/robust.rs`, "Unmeasured states"): its controller is the gain
/// on the model's and the weights' states, run as for the road heights.
pub fn robust_controller(
    nominal: &Derivation,
    result: &RobustSynthesis,
) -> Result<Controller, RobustError> {
    let plant = nominal_robust_plant(nominal, result.road_pole)?;
    let (a, b2, k) = match result.road_pole {
        None => (
            plant.a().clone(),
            plant.b2().clone(),
            result.design.k.clone(),
        ),
        Some(_) => without_road_states(nominal, &plant, &result.design.k)?,
    };
    export_with(nominal, &a, &b2, &k)
}

/// A plant's A and B₂ and a gain K.
type PlantAndGain = (
    nalgebra::DMatrix<f64>,
    nalgebra::DMatrix<f64>,
    nalgebra::DMatrix<f64>,
);

/// The design's plant and gain on `road = "velocity"` without the road filter's states
/// (after the model's): the gain's columns there must be zero, and no weight's filter may be
/// driven by the road height (its controller state could not be computed without it).
fn without_road_states(
    nominal: &Derivation,
    plant: &crate::control::GeneralizedPlant,
    k: &nalgebra::DMatrix<f64>,
) -> Result<PlantAndGain, RobustError> {
    let n = nominal.state_space.state_names.len();
    let roads = nominal.state_space.disturbance_displacements().len();
    let refuse = |why: &str| RobustError::Setting {
        setting: crate::spec::synthesis::Setting::Robust,
        message: format!(
            "the robust design on `road = \"velocity\"` is not exported: {why}, which the \
             controller cannot compute from the model's states; expected a design whose gain \
             and filters do without the road heights"
        ),
    };
    if k.ncols() != plant.nstates() || k.columns(n, roads).iter().any(|&v| v != 0.0) {
        return Err(refuse("its gain uses the road filter's states"));
    }
    let filters = plant.nstates() - n - roads;
    if plant
        .a()
        .view((n + roads, n), (filters, roads))
        .iter()
        .any(|&v| v != 0.0)
    {
        return Err(refuse("a weight's filter is driven by the road height"));
    }
    Ok((
        plant
            .a()
            .clone()
            .remove_rows(n, roads)
            .remove_columns(n, roads),
        plant.b2().clone().remove_rows(n, roads),
        k.clone().remove_columns(n, roads),
    ))
}

/// [`robust_controller`] of a gain on the plant without a road filter (the tests' entry).
#[cfg(test)]
fn export(nominal: &Derivation, design: &RobustDesign) -> Result<Controller, RobustError> {
    let plant = nominal_robust_plant(nominal, None)?;
    export_with(nominal, plant.a(), plant.b2(), &design.k)
}

/// The controller of the gain `k` on the plant (A, B₂) whose states are the model's, then
/// the weights' filters.
fn export_with(
    nominal: &Derivation,
    a: &nalgebra::DMatrix<f64>,
    b2: &nalgebra::DMatrix<f64>,
    k: &nalgebra::DMatrix<f64>,
) -> Result<Controller, RobustError> {
    let n = nominal.state_space.a.nrows();
    let total = a.nrows();
    let nu = b2.ncols();
    if k.shape() != (nu, total) {
        return Err(RobustError::System(
            crate::control::SystemError::DimensionMismatch {
                name: "robust gain K",
                got: k.shape(),
                expected: (nu, total),
            },
        ));
    }
    if total == n {
        return Ok(Controller::StateFeedback { k: k.clone() });
    }
    let nc = total - n;
    let (k_x, k_c) = (k.columns(0, n), k.columns(n, nc));
    let a_cm = a.view((n, 0), (nc, n));
    let a_cc = a.view((n, n), (nc, nc));
    let b2_c = b2.rows(n, nc);
    let ac = a_cc + b2_c * k_c;
    let bc = a_cm + b2_c * k_x;
    let mut cc = k_c.into_owned();
    let mut dc = k_x.into_owned();
    // The actuator states are the last ones, one per `actuator_bandwidth` entry in its order
    // (as the design appends them).
    let actuators = super::robust::actuator_controls(nominal);
    let first_actuator = nc - actuators.len();
    for (i, &j) in actuators.iter().enumerate() {
        cc.row_mut(j).fill(0.0);
        cc[(j, first_actuator + i)] = 1.0;
        dc.row_mut(j).fill(0.0);
    }
    Ok(Controller::DynamicStateFeedback { ac, bc, cc, dc })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::closed_loop::ClosedLoop;
    use nalgebra::DMatrix;
    use std::path::Path;

    fn quarter_car_with(keys: &str) -> Derivation {
        let text = std::fs::read_to_string("specs/quarter_car.toml")
            .unwrap()
            .replacen(
                "energy_from = \"bump\"",
                &format!("energy_from = \"bump\"\n{keys}"),
                1,
            );
        let spec = crate::spec::from_str(Path::new("specs/quarter_car.toml"), &text).unwrap();
        Derivation::from_spec(&spec).unwrap()
    }

    /// A design with the gain `k`, the only field the export reads (the others are unit values).
    fn design_with(k: &DMatrix<f64>) -> RobustDesign {
        RobustDesign {
            k: k.clone(),
            gamma: 1.0,
            gamma_reached: 1.0,
            gain_norm: 1.0,
            vertices: Vec::new(),
            iterations: 0,
            point: crate::control::LevelPoint::LeastEffort,
            limits_factor: None,
            limits_raised: None,
        }
    }

    /// The model in closed loop with the exported controller is the design's nominal closed
    /// loop A' + B₂'K, state for state (the filters' states in the design's order): the same
    /// sums of the same products, so equal to rounding.
    fn assert_nominal_loop_is_the_designs(d: &Derivation, nc: usize) {
        // The design's gain does not matter for the identity: any K of the right shape.
        let plant = nominal_robust_plant(d, None).unwrap();
        let k = DMatrix::from_fn(plant.ncontrols(), plant.nstates(), |i, j| {
            (1.0 + i as f64) * (j as f64 - 2.5) * 37.0
        });
        let design = design_with(&k);
        let controller = export(d, &design).unwrap();
        assert_eq!(controller.order(), nc);
        let exported = ClosedLoop::new(&d.state_space, Some(&controller)).unwrap();
        let designed = plant.a() + plant.b2() * &k;
        let scale = designed.amax();
        assert!(
            (&exported.a - &designed).amax() <= 1e-12 * scale,
            "{}",
            (&exported.a - &designed).amax()
        );
        let road = plant.b1();
        assert!((&exported.b - road).amax() <= 1e-12 * road.amax());
    }

    #[test]
    fn a_wk_filter_runs_inside_the_controller() {
        assert_nominal_loop_is_the_designs(&quarter_car_with("wk = [\"body_acc\"]"), 8);
    }

    #[test]
    fn an_actuator_model_runs_inside_the_controller() {
        let d = quarter_car_with("actuator_bandwidth = { f = 300.0 }");
        assert_nominal_loop_is_the_designs(&d, 1);
    }

    #[test]
    fn without_filters_the_controller_is_the_gain() {
        let d = quarter_car_with("");
        let k = DMatrix::from_row_slice(1, 4, &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(
            export(&d, &design_with(&k)).unwrap(),
            Controller::StateFeedback { k }
        );
    }
}
