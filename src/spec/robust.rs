//! `[synthesis.robust]` of a spec: the robust and constrained state feedback, checked against
//! the rest of the spec and resolved into plain names and numbers ([`RobustSettings`]).
//!
//! ```toml
//! [synthesis.robust]
//! energy_from = "bump"          # or energy = 1e-3: the bound E on ∫wᵀw dt
//! wk = ["seat_acc"]             # outputs W_k-weighted before the norm
//! actuator_bandwidth = { f = 300.0 }   # rad/s, first-order actuator
//! output_weights = { tyre_defl = 0 }   # overrides of [synthesis.output_weights]
//! comfort_reduction = { seat_acc = 0.6 }  # W_k RMS ≥ 60 % below the passive car's, per vertex
//!
//! [synthesis.robust.parameters] # absolute [min, max] in the parameter's unit
//! m_s = [270, 375]
//!
//! [synthesis.robust.faults]
//! may_fail = ["f"]
//! effectiveness = 0.0           # share of the force a failed actuator still gives
//! at_once = 1
//!
//! [[synthesis.robust.limits]]   # exactly one of output / travel / tyre_load / control
//! travel = "suspension"
//! limit = 0.05
//! ```
//!
//! (`limits_proof = "per_vertex"` beside the limits: where one Lyapunov matrix cannot prove
//! them together, each vertex's own closed loop is checked against them instead.)
//!
//! Ranges are absolute rather than relative to the value: a load range is written as the
//! masses one weighs (empty and full), and the nominal value need not be its midpoint. Here
//! only the file is checked (names, kinds, signs, sizes); what needs the model (an output's
//! feedthrough, a tyre's static load) is checked where the design is built, in
//! [`crate::synthesis::robust`], with the limit's location.

use indexmap::IndexMap;
use toml::Spanned;

use super::error::SpecError;
use super::roles::spring_role;
use super::schema::{
    ElementRole, EnergyScenario, LimitDeclaration, LimitsProofDeclaration, RoadModel,
    RobustSection, SpecFile,
};
use super::source::{Location, SourceText};
use super::synthesis::{SETTING_RANGE, unknown_name};

/// The most plants a robust design may have to serve (corners times fault modes): each adds
/// LMIs of the model's size to one solve, and a solve of the 8-DOF car with 20 takes seconds.
pub(crate) const MAX_VERTICES: usize = 64;

/// The bound on the disturbance energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnergyBound {
    /// A number, E.
    Value(f64),
    /// The energy of a scenario's w(t).
    Of(EnergyScenario),
}

/// What a limit is on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LimitTarget {
    /// A performance output.
    Output(String),
    /// The travel of a suspension spring.
    Travel(String),
    /// The dynamic load of a tyre, as a ratio to its static load.
    TyreLoad(String),
    /// A control.
    Control(String),
}

impl std::fmt::Display for LimitTarget {
    /// As reports name it: `travel of suspension`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LimitTarget::Output(n) => write!(f, "output {n}"),
            LimitTarget::Travel(n) => write!(f, "travel of {n}"),
            LimitTarget::TyreLoad(n) => write!(f, "tyre load ratio of {n}"),
            LimitTarget::Control(n) => write!(f, "control {n}"),
        }
    }
}

/// One hard limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// The signal.
    pub target: LimitTarget,
    /// |signal| ≤ limit.
    pub limit: f64,
}

/// The fault modes asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct Faults {
    /// The controls whose actuators may fail.
    pub may_fail: Vec<String>,
    /// The share of the force a failed actuator still delivers.
    pub effectiveness: f64,
    /// How many may fail together.
    pub at_once: usize,
}

/// `[synthesis.robust]`, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSettings {
    /// The energy bound, if given.
    pub energy: Option<EnergyBound>,
    /// Parameter → (min, max), in spec order.
    pub parameters: Vec<(String, f64, f64)>,
    /// The fault modes, if any.
    pub faults: Option<Faults>,
    /// The limits, in spec order.
    pub limits: Vec<Limit>,
    /// `limits_proof = "per_vertex"`: where one Lyapunov matrix cannot prove the limits
    /// together, they are verified on each vertex's own closed loop instead.
    pub limits_per_vertex: bool,
    /// Performance outputs weighted by W_k.
    pub wk: Vec<String>,
    /// Control → actuator bandwidth (rad/s).
    pub actuator_bandwidth: IndexMap<String, f64>,
    /// Performance output → weight, overriding `[synthesis.output_weights]`.
    pub output_weights: IndexMap<String, f64>,
    /// The road as the design sees it: `None` the heights themselves, `Some(n₀)` the
    /// first-order road filter of cut-off wavenumber n₀ (cycles/m) driven by w.
    pub road_cutoff: Option<f64>,
    /// Groups of disturbances that share one input of the design (`shared_inputs`), in
    /// spec order.
    pub shared_inputs: Vec<Vec<String>>,
    /// Performance output → the least reduction of its W_k-weighted RMS against the passive
    /// car promised at every vertex (`comfort_reduction`), in spec order.
    pub comfort_reduction: IndexMap<String, f64>,
}

/// The cut-off wavenumber of `road = "velocity"` without `cutoff_wavenumber`, cycles/m.
pub(crate) const DEFAULT_CUTOFF_WAVENUMBER: f64 = 0.01;

/// The share of the force a failed actuator delivers without `effectiveness`.
pub(crate) const DEFAULT_EFFECTIVENESS: f64 = 0.0;

/// How many actuators fail together without `at_once`.
pub(crate) const DEFAULT_AT_ONCE: usize = 1;

impl RobustSettings {
    /// The settings of a validated section.
    pub fn from_section(section: &RobustSection) -> RobustSettings {
        let map = |m: &IndexMap<Spanned<String>, Spanned<f64>>| {
            m.iter()
                .map(|(k, v)| (k.get_ref().clone(), *v.get_ref()))
                .collect()
        };
        let names = |list: &[Spanned<String>]| list.iter().map(|n| n.get_ref().clone()).collect();
        RobustSettings {
            energy: match (&section.energy, &section.energy_from) {
                (Some(e), _) => Some(EnergyBound::Value(*e.get_ref())),
                (None, Some(s)) => Some(EnergyBound::Of(*s.get_ref())),
                (None, None) => None,
            },
            parameters: section
                .parameters
                .iter()
                .map(|(name, range)| {
                    let r = range.get_ref();
                    (name.get_ref().clone(), *r[0].get_ref(), *r[1].get_ref())
                })
                .collect(),
            faults: section.faults.as_ref().map(|f| Faults {
                may_fail: names(f.may_fail.get_ref()),
                effectiveness: f
                    .effectiveness
                    .as_ref()
                    .map_or(DEFAULT_EFFECTIVENESS, |e| *e.get_ref()),
                at_once: f
                    .at_once
                    .as_ref()
                    .map_or(DEFAULT_AT_ONCE, |n| *n.get_ref() as usize),
            }),
            limits: section
                .limits
                .iter()
                .filter_map(|l| {
                    Some(Limit {
                        target: target(l)?.0,
                        limit: *l.limit.get_ref(),
                    })
                })
                .collect(),
            limits_per_vertex: matches!(
                section.limits_proof.as_ref().map(|p| *p.get_ref()),
                Some(LimitsProofDeclaration::PerVertex)
            ),
            wk: names(&section.wk),
            actuator_bandwidth: map(&section.actuator_bandwidth),
            output_weights: map(&section.output_weights),
            road_cutoff: match section.road.as_ref().map(|r| *r.get_ref()) {
                Some(RoadModel::Velocity) => Some(
                    section
                        .cutoff_wavenumber
                        .as_ref()
                        .map_or(DEFAULT_CUTOFF_WAVENUMBER, |n| *n.get_ref()),
                ),
                Some(RoadModel::Height) | None => None,
            },
            shared_inputs: section
                .shared_inputs
                .iter()
                .map(|group| names(group.get_ref()))
                .collect(),
            comfort_reduction: map(&section.comfort_reduction),
        }
    }

    /// The comfort outputs of the design: those of `wk`, then those of `comfort_reduction`
    /// not among them, each with its promised reduction (`None`: reported only).
    pub fn comfort_outputs(&self) -> Vec<(String, Option<f64>)> {
        let mut outputs: Vec<(String, Option<f64>)> = self
            .wk
            .iter()
            .map(|o| (o.clone(), self.comfort_reduction.get(o).copied()))
            .collect();
        for (o, &r) in &self.comfort_reduction {
            if !self.wk.contains(o) {
                outputs.push((o.clone(), Some(r)));
            }
        }
        outputs
    }

    /// The number of fault modes: none failed, then every set of up to `at_once`.
    pub fn fault_mode_count(&self) -> usize {
        self.faults.as_ref().map_or(1, |f| {
            (0..=f.at_once.min(f.may_fail.len()))
                .map(|k| binomial(f.may_fail.len(), k))
                .sum()
        })
    }

    /// The number of plants the design serves: corners times fault modes.
    pub fn vertex_count(&self) -> usize {
        (1usize << self.parameters.len().min(usize::BITS as usize - 1))
            .saturating_mul(self.fault_mode_count())
    }
}

fn binomial(n: usize, k: usize) -> usize {
    (0..k).fold(1usize, |acc, i| acc.saturating_mul(n - i) / (i + 1))
}

/// The signal a limit names and the key that names it, if exactly one key does.
fn target(l: &LimitDeclaration) -> Option<(LimitTarget, &Spanned<String>)> {
    let given = given_targets(l);
    match given.as_slice() {
        [(kind, name)] => Some((
            match *kind {
                "output" => LimitTarget::Output(name.get_ref().clone()),
                "travel" => LimitTarget::Travel(name.get_ref().clone()),
                "tyre_load" => LimitTarget::TyreLoad(name.get_ref().clone()),
                _ => LimitTarget::Control(name.get_ref().clone()),
            },
            *name,
        )),
        _ => None,
    }
}

fn given_targets(l: &LimitDeclaration) -> Vec<(&'static str, &Spanned<String>)> {
    [
        ("output", &l.output),
        ("travel", &l.travel),
        ("tyre_load", &l.tyre_load),
        ("control", &l.control),
    ]
    .into_iter()
    .filter_map(|(k, v)| v.as_ref().map(|v| (k, v)))
    .collect()
}

/// Where a limit is written: the key naming its signal (of several, the last written, the
/// one too many; of none, its `limit`).
pub(super) fn limit_location(l: &LimitDeclaration, source: &SourceText) -> Location {
    let offset = given_targets(l)
        .iter()
        .map(|(_, name)| name.span().start)
        .max()
        .unwrap_or(l.limit.span().start);
    source.location(offset)
}

/// Checks of `[synthesis.robust]`; the errors in no particular order.
pub(crate) fn validate(
    file: &SpecFile,
    section: &RobustSection,
    source: &SourceText,
) -> Vec<SpecError> {
    let mut errors = Vec::new();
    let value_error = |offset: usize, message: String| SpecError::Value {
        location: source.location(offset),
        message,
    };
    let (low, high) = SETTING_RANGE;
    let in_range = |v: f64| v.is_finite() && (low..=high).contains(&v);
    let names_of = |list: &[super::schema::Output]| -> Vec<String> {
        list.iter().map(|o| o.name.get_ref().clone()).collect()
    };
    let performance = names_of(&file.performance_outputs);
    let controls: Vec<String> = file
        .controls
        .iter()
        .map(|c| c.name.get_ref().clone())
        .collect();
    let parameters: Vec<String> = file
        .parameters
        .keys()
        .map(|k| k.get_ref().clone())
        .collect();

    match (&section.energy, &section.energy_from) {
        (Some(_), Some(from)) => errors.push(value_error(
            from.span().start,
            "both `energy` and `energy_from` in [synthesis.robust]; expected one of them"
                .to_string(),
        )),
        (Some(e), None) if !in_range(*e.get_ref()) => errors.push(value_error(
            e.span().start,
            format!(
                "`energy` in [synthesis.robust] is {}; expected a number in [1e-12, 1e12]",
                e.get_ref()
            ),
        )),
        _ => {}
    }
    if section.energy.is_none() && section.energy_from.is_none() && !section.limits.is_empty() {
        errors.push(SpecError::Structure {
            location: limit_location(&section.limits[0], source),
            message: "a limit in [[synthesis.robust.limits]] needs a disturbance energy bound; \
                      expected `energy = E` (∫wᵀw dt) or `energy_from = \"bump\"` in \
                      [synthesis.robust]"
                .to_string(),
        });
    }

    if let Some(proof) = &section.limits_proof
        && section.limits.is_empty()
    {
        errors.push(value_error(
            proof.span().start,
            "`limits_proof` in [synthesis.robust] without a limit; expected it only with \
             [[synthesis.robust.limits]], whose proof it chooses"
                .to_string(),
        ));
    }

    let velocity = matches!(
        section.road.as_ref().map(|r| *r.get_ref()),
        Some(RoadModel::Velocity)
    );
    if let Some(n0) = &section.cutoff_wavenumber {
        let v = *n0.get_ref();
        if !velocity {
            errors.push(value_error(
                n0.span().start,
                "`cutoff_wavenumber` in [synthesis.robust] without `road = \"velocity\"`; \
                 expected it only with the velocity road, whose filter it sets"
                    .to_string(),
            ));
        } else if !in_range(v) {
            errors.push(value_error(
                n0.span().start,
                format!(
                    "`cutoff_wavenumber` in [synthesis.robust] is {v}; expected a number in \
                     [1e-12, 1e12] (cycles/m)"
                ),
            ));
        }
    }
    if let Some(road) = section.road.as_ref().filter(|_| velocity)
        && let Some(d) = file.disturbances.iter().find(|d| d.road.is_none())
    {
        errors.push(value_error(
            road.span().start,
            format!(
                "`road = \"velocity\"` in [synthesis.robust], but disturbance `{}` has no road \
                 position; expected every disturbance declared with `road = {{ behind = ..., \
                 track = ... }}` (the filter is a road under each wheel)",
                d.name.get_ref()
            ),
        ));
    }

    let disturbances: Vec<String> = file
        .disturbances
        .iter()
        .map(|d| d.name.get_ref().clone())
        .collect();
    for group in &section.shared_inputs {
        let members = group.get_ref();
        if members.len() < 2 {
            errors.push(value_error(
                group.span().start,
                format!(
                    "a group of `shared_inputs` in [synthesis.robust] has {}; expected two or \
                     more disturbances that share one input",
                    crate::wording::count(members.len(), "name")
                ),
            ));
        }
        for name in members {
            errors.extend(unknown_name(
                source,
                name,
                &disturbances,
                "`shared_inputs` of [synthesis.robust]",
                "a disturbance",
            ));
        }
    }
    let shared: Vec<_> = section
        .shared_inputs
        .iter()
        .flat_map(|g| g.get_ref())
        .map(|n| (n, "a disturbance that shares an input"))
        .collect();
    errors.extend(super::validate::duplicates(
        source,
        &shared,
        "in `shared_inputs` of [synthesis.robust]",
    ));

    for (name, range) in &section.parameters {
        errors.extend(unknown_name(
            source,
            name,
            &parameters,
            "[synthesis.robust.parameters]",
            "a parameter",
        ));
        let values = range.get_ref();
        let at = range.span().start;
        let Some(parameter) = file
            .parameters
            .iter()
            .find(|(k, _)| k.get_ref() == name.get_ref())
            .map(|(_, p)| p)
        else {
            continue;
        };
        if values.len() != 2 || values.iter().any(|v| !v.get_ref().is_finite()) {
            errors.push(value_error(
                at,
                format!(
                    "the range of `{name}` in [synthesis.robust.parameters] has {}; expected \
                     two finite ones, [min, max]",
                    crate::wording::count(values.len(), "number")
                ),
            ));
            continue;
        }
        let (min, max) = (*values[0].get_ref(), *values[1].get_ref());
        let value = *parameter.value.get_ref();
        if min >= max {
            errors.push(value_error(
                at,
                format!("the range of `{name}` is [{min}, {max}]; expected min < max"),
            ));
        } else if !(min..=max).contains(&value) {
            errors.push(value_error(
                at,
                format!(
                    "the range of `{name}` is [{min}, {max}], which leaves out its value \
                     {value}; expected a range that contains it (the nominal design's model)"
                ),
            ));
        } else if parameter.positive && min <= 0.0 {
            errors.push(value_error(
                at,
                format!(
                    "the range of `{name}` starts at {min}, but the parameter is declared \
                     positive; expected min > 0"
                ),
            ));
        }
    }

    if let Some(faults) = &section.faults {
        let list = faults.may_fail.get_ref();
        if list.is_empty() {
            errors.push(value_error(
                faults.may_fail.span().start,
                "empty `may_fail` in [synthesis.robust.faults]; expected the names of one or \
                 more controls"
                    .to_string(),
            ));
        }
        for name in list {
            errors.extend(unknown_name(
                source,
                name,
                &controls,
                "`may_fail` of [synthesis.robust.faults]",
                "a control",
            ));
        }
        let named: Vec<_> = list
            .iter()
            .map(|n| (n, "an actuator that may fail"))
            .collect();
        errors.extend(super::validate::duplicates(
            source,
            &named,
            "in `may_fail` of [synthesis.robust.faults]",
        ));
        if let Some(e) = &faults.effectiveness {
            let v = *e.get_ref();
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                errors.push(value_error(
                    e.span().start,
                    format!(
                        "`effectiveness` in [synthesis.robust.faults] is {v}; expected a \
                         number in [0, 1) (the share of the force a failed actuator gives)"
                    ),
                ));
            }
        }
        if let Some(n) = &faults.at_once {
            let v = *n.get_ref();
            if v < 1 || v as usize > list.len().max(1) {
                errors.push(value_error(
                    n.span().start,
                    format!(
                        "`at_once` in [synthesis.robust.faults] is {v}; expected 1 … {} (the \
                         number of actuators in `may_fail`)",
                        list.len().max(1)
                    ),
                ));
            }
        }
    }

    let suspensions: Vec<String> = spring_names(file, ElementRole::Suspension);
    let tyres: Vec<String> = spring_names(file, ElementRole::Tyre);
    for l in &section.limits {
        let given = given_targets(l);
        if given.len() != 1 {
            errors.push(SpecError::Structure {
                location: limit_location(l, source),
                message: format!(
                    "a [[synthesis.robust.limits]] entry names {} ({}); expected exactly one \
                     of `output`, `travel`, `tyre_load`, `control`",
                    crate::wording::count(given.len(), "signal"),
                    given.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", ")
                ),
            });
        }
        for (kind, name) in given {
            let (names, what) = match kind {
                "output" => (&performance, "a performance output"),
                "travel" => (&suspensions, "a suspension spring"),
                "tyre_load" => (&tyres, "a tyre spring"),
                _ => (&controls, "a control"),
            };
            errors.extend(unknown_name(
                source,
                name,
                names,
                &format!("`{kind}` of [[synthesis.robust.limits]]"),
                what,
            ));
        }
        if !in_range(*l.limit.get_ref()) {
            errors.push(value_error(
                l.limit.span().start,
                format!(
                    "`limit` in [[synthesis.robust.limits]] is {}; expected a number in \
                     [1e-12, 1e12]",
                    l.limit.get_ref()
                ),
            ));
        }
    }

    for name in &section.wk {
        errors.extend(unknown_name(
            source,
            name,
            &performance,
            "`wk` of [synthesis.robust]",
            "a performance output",
        ));
    }
    let named: Vec<_> = section
        .wk
        .iter()
        .map(|n| (n, "a W_k-weighted output"))
        .collect();
    errors.extend(super::validate::duplicates(
        source,
        &named,
        "in `wk` of [synthesis.robust]",
    ));
    let weights = file.synthesis.as_ref().map(|s| &s.control_weights);
    for (name, omega) in &section.actuator_bandwidth {
        errors.extend(unknown_name(
            source,
            name,
            &controls,
            "`actuator_bandwidth` of [synthesis.robust]",
            "a control",
        ));
        if !in_range(*omega.get_ref()) {
            errors.push(value_error(
                omega.span().start,
                format!(
                    "the bandwidth of `{name}` is {}; expected a number in [1e-12, 1e12] (rad/s)",
                    omega.get_ref()
                ),
            ));
        }
        if controls.contains(name.get_ref())
            && !weights.is_some_and(|w| w.keys().any(|k| k.get_ref() == name.get_ref()))
        {
            errors.push(SpecError::Structure {
                location: source.location(name.span().start),
                message: format!(
                    "`{name}` has an actuator bandwidth but no weight; expected `{name} = ρ` in \
                     [synthesis.control_weights] (ρ weighs the command of the actuator)"
                ),
            });
        }
    }
    for (name, weight) in &section.output_weights {
        errors.extend(unknown_name(
            source,
            name,
            &performance,
            "`output_weights` of [synthesis.robust]",
            "a performance output",
        ));
        let v = *weight.get_ref();
        if !(v == 0.0 || in_range(v)) {
            errors.push(value_error(
                weight.span().start,
                format!(
                    "the robust weight of `{name}` is {v}; expected 0 or a number in [1e-12, 1e12]"
                ),
            ));
        }
    }

    for (name, reduction) in &section.comfort_reduction {
        errors.extend(unknown_name(
            source,
            name,
            &performance,
            "`comfort_reduction` of [synthesis.robust]",
            "a performance output",
        ));
        let v = *reduction.get_ref();
        if !(v.is_finite() && (0.0..1.0).contains(&v)) {
            errors.push(value_error(
                reduction.span().start,
                format!(
                    "the comfort reduction of `{name}` is {v}; expected a number in [0, 1) (the \
                     least share by which its W_k-weighted RMS is below the passive car's)"
                ),
            ));
        }
    }

    if errors.is_empty() {
        let settings = RobustSettings::from_section(section);
        let count = settings.vertex_count();
        if count > MAX_VERTICES {
            let at = section
                .parameters
                .keys()
                .next()
                .map(|k| k.span().start)
                .or(section.faults.as_ref().map(|f| f.may_fail.span().start))
                .unwrap_or(0);
            errors.push(value_error(
                at,
                format!(
                    "[synthesis.robust] asks for {count} plants ({} corners of the parameter \
                     box times {} fault modes); expected at most {MAX_VERTICES}: fewer \
                     uncertain parameters or fault modes",
                    1usize << settings.parameters.len().min(63),
                    settings.fault_mode_count()
                ),
            ));
        }
    }
    errors
}

/// The names of the springs with a role (declared, or by the name rules).
fn spring_names(file: &SpecFile, role: ElementRole) -> Vec<String> {
    (0..file.springs.len())
        .filter(|&i| spring_role(file, i) == Some(role))
        .filter_map(|i| file.springs[i].name.clone())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_counts_are_corners_times_fault_modes() {
        let mut s = RobustSettings {
            energy: None,
            parameters: vec![("a".into(), 1.0, 2.0), ("b".into(), 1.0, 2.0)],
            faults: None,
            limits: vec![],
            limits_per_vertex: false,
            wk: vec![],
            actuator_bandwidth: IndexMap::new(),
            output_weights: IndexMap::new(),
            road_cutoff: None,
            shared_inputs: vec![],
            comfort_reduction: IndexMap::new(),
        };
        assert_eq!(s.vertex_count(), 4);
        s.faults = Some(Faults {
            may_fail: vec!["f1".into(), "f2".into(), "f3".into(), "f4".into()],
            effectiveness: 0.0,
            at_once: 2,
        });
        assert_eq!(s.fault_mode_count(), 1 + 4 + 6);
        assert_eq!(s.vertex_count(), 44);
    }
}
