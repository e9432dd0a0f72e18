//! The variables of an FMU: which quantity of the [`Plan`] each one is, its name, causality
//! and value reference, in the order the C wrapper stores them (`v[vr]`): parameters,
//! inputs, outputs, states, state derivatives.
//!
//! Names are the spec's. The FMI requires them to be unique, and the spec only makes them
//! unique within each list (`susp_defl` may be a performance and a measured output): a name
//! already taken by an earlier variable is qualified by its group (`measured.susp_defl`, a
//! structured name that no spec identifier can be, since identifiers have no `.`).

use super::Loop;
use crate::codegen::Plan;
use crate::codegen::plan::Named;
use crate::expr::print::double_literal;
use std::collections::BTreeSet;

/// What a variable may be set as, as the wrapper's `enum kind` numbers it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A tunable parameter.
    Parameter = 0,
    /// An input (a control of the plant, a disturbance).
    Input = 1,
    /// An output (performance, measured, the controls of a closed loop).
    Output = 2,
    /// A continuous state.
    State = 3,
    /// The derivative of a state.
    Derivative = 4,
}

/// One scalar variable, an FMI 2 `<ScalarVariable>` of modelDescription.xml, in plain text
/// (escaping is the templates' context's job).
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// Name (structured naming convention).
    pub name: String,
    /// What it is.
    pub kind: Kind,
    /// Unit, as the spec writes it (may be empty).
    pub unit: String,
    /// Description (may be empty).
    pub description: String,
    /// Start value, as a literal (parameters, inputs, states).
    pub start: Option<String>,
    /// For a derivative: the value reference of its state.
    pub derivative_of: Option<usize>,
}

impl ScalarVariable {
    /// FMI `causality`.
    pub fn causality(&self) -> &'static str {
        match self.kind {
            Kind::Parameter => "parameter",
            Kind::Input => "input",
            Kind::Output => "output",
            Kind::State | Kind::Derivative => "local",
        }
    }

    /// FMI `variability`.
    pub fn variability(&self) -> &'static str {
        match self.kind {
            Kind::Parameter => "tunable",
            _ => "continuous",
        }
    }

    /// FMI `initial` (none where the default applies: inputs).
    pub fn initial(&self) -> Option<&'static str> {
        match self.kind {
            Kind::Parameter | Kind::State => Some("exact"),
            Kind::Output | Kind::Derivative => Some("calculated"),
            Kind::Input => None,
        }
    }
}

/// Where each group starts in the value array.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Offsets {
    /// Parameters.
    pub parameters: usize,
    /// Controls (inputs of the plant, outputs of a closed loop).
    pub controls: usize,
    /// Disturbances (inputs).
    pub disturbances: usize,
    /// Performance outputs.
    pub performance: usize,
    /// Measured outputs.
    pub measured: usize,
    /// States (the plant's, then the controller's).
    pub states: usize,
    /// State derivatives, in the order of the states.
    pub derivatives: usize,
}

/// The variables of one FMU and where its groups start.
#[derive(Clone, Debug)]
pub struct Table {
    /// In value-reference order.
    pub variables: Vec<ScalarVariable>,
    /// Group offsets.
    pub offsets: Offsets,
    /// Number of continuous states (plant and continuous controller).
    pub states: usize,
}

/// Names given so far; qualifies a taken one by its group.
#[derive(Default)]
struct TakenNames(BTreeSet<String>);

impl TakenNames {
    fn claim(&mut self, group: &str, name: &str) -> String {
        let name = if self.0.contains(name) {
            format!("{group}.{name}")
        } else {
            name.to_string()
        };
        self.0.insert(name.clone());
        name
    }
}

/// A table being built: its variables in value-reference order and the names they took.
#[derive(Default)]
struct TableBuilder {
    variables: Vec<ScalarVariable>,
    names: TakenNames,
}

/// The start value of inputs and states.
const ZERO: Option<&str> = Some("0.0");

impl TableBuilder {
    /// Appends one variable of `group`.
    fn push(&mut self, group: &str, named: &Named, kind: Kind, start: Option<String>) {
        self.variables.push(ScalarVariable {
            name: self.names.claim(group, &named.name),
            kind,
            unit: named.unit.clone(),
            description: named.description.clone(),
            start,
            derivative_of: None,
        });
    }

    /// Appends a variable of `group` for each of `list`, all with `start`; returns where
    /// the group starts.
    fn group(&mut self, group: &str, list: &[Named], kind: Kind, start: Option<&str>) -> usize {
        let at = self.variables.len();
        for named in list {
            self.push(group, named, kind, start.map(str::to_string));
        }
        at
    }
}

/// The variable table of `kind` for `plan` (which must hold the controller `kind` needs).
pub(crate) fn table(plan: &Plan, kind: Loop) -> Table {
    let mut built = TableBuilder::default();
    // The parameters come first, at offset 0.
    let mut offsets = Offsets::default();
    for (named, value) in &plan.parameters {
        built.push(
            "parameter",
            named,
            Kind::Parameter,
            Some(double_literal(*value)),
        );
    }
    // The controls are the plant's inputs, and outputs of a closed loop (after y).
    if kind == Loop::Plant {
        offsets.controls = built.group("control", &plan.controls, Kind::Input, ZERO);
    }
    offsets.disturbances = built.group("disturbance", &plan.disturbances, Kind::Input, ZERO);
    offsets.performance = built.group("performance", &plan.performance, Kind::Output, None);
    offsets.measured = built.group("measured", &plan.measured, Kind::Output, None);
    if kind != Loop::Plant {
        offsets.controls = built.group("control", &plan.controls, Kind::Output, None);
    }
    offsets.states = built.group("state", &plan.states, Kind::State, ZERO);
    // A continuous dynamic controller's states follow the plant's.
    let which = match kind {
        Loop::RobustStateFeedback => "robust state feedback",
        _ => "output-feedback controller",
    };
    let controller: Vec<Named> = (1..=kind.controller_order(plan))
        .map(|i| Named {
            name: format!("controller.x{i}"),
            unit: String::new(),
            description: format!("state {i} of the {which}"),
        })
        .collect();
    built.group("controller", &controller, Kind::State, ZERO);
    let mut variables = built.variables;
    let states = variables.len() - offsets.states;
    offsets.derivatives = variables.len();
    for i in 0..states {
        let state = &variables[offsets.states + i];
        let unit = per_second(&state.unit);
        let derivative = ScalarVariable {
            name: format!("der({})", state.name),
            kind: Kind::Derivative,
            unit,
            description: format!("time derivative of {}", state.name),
            start: None,
            derivative_of: Some(offsets.states + i),
        };
        variables.push(derivative);
    }
    Table {
        variables,
        offsets,
        states,
    }
}

/// The unit of a time derivative of a quantity in `unit` (`m` → `m/s`, `m/s` → `m/s^2`);
/// empty when the quantity has none.
fn per_second(unit: &str) -> String {
    let unit = unit.trim();
    if unit.is_empty() {
        return String::new();
    }
    match unit.strip_suffix("/s") {
        Some(base) => format!("{base}/s^2"),
        None if unit.contains(['/', ' ', '*']) => format!("({unit})/s"),
        None => format!("{unit}/s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_taken_name_is_qualified_by_its_group() {
        let mut names = TakenNames::default();
        assert_eq!(names.claim("performance", "susp_defl"), "susp_defl");
        assert_eq!(names.claim("measured", "susp_defl"), "measured.susp_defl");
        assert_eq!(names.claim("measured", "body_vel"), "body_vel");
    }

    #[test]
    fn derivative_units() {
        assert_eq!(per_second("m"), "m/s");
        assert_eq!(per_second("m/s"), "m/s^2");
        assert_eq!(per_second("rad"), "rad/s");
        assert_eq!(per_second("N m/rad"), "(N m/rad)/s");
        assert_eq!(per_second(""), "");
    }
}
