//! Phase 1: from a validated spec to a [`Model`] — symbols declared, expressions parsed, energy
//! contributions and generalized forces formed.
//!
//! Each element contributes one term (a mass ½·m·ṡ², a spring ½·k·s², gravity m·g·h, a damper
//! ½·c·ṡ²); raw `[energies]` expressions contribute their terms. Keeping the terms separate lets
//! the Euler–Lagrange step differentiate each term only by the coordinates it contains, so the
//! cost grows with the number of terms, not with terms × coordinates.

use super::error::ModelError;
use crate::expr::{
    self, Atom, Expr, Overgrown, Symbol, SymbolKind, SymbolTable, parse, time_derivative,
};
use crate::spec::schema::ExprText;
use crate::spec::{Location, Spec, SpecError};
use std::collections::BTreeSet;

/// A parameter with its default value.
#[derive(Clone, Debug)]
pub struct ParameterInfo {
    /// The symbol.
    pub symbol: Symbol,
    /// Name as in the spec.
    pub name: String,
    /// Value (SI units).
    pub value: f64,
    /// Unit, free text.
    pub unit: String,
    /// Free text.
    pub description: String,
}

/// A named variable (coordinate, control or disturbance).
#[derive(Clone, Debug)]
pub struct VariableInfo {
    /// The symbol.
    pub symbol: Symbol,
    /// Name as in the spec.
    pub name: String,
    /// Where the spec declares it (errors about a coordinate point here).
    pub location: Location,
    /// Unit, free text.
    pub unit: String,
    /// Free text.
    pub description: String,
}

/// One term of an energy (or a generalized force) and the spec expression it comes from.
#[derive(Clone, Debug)]
pub struct Term {
    /// The term.
    pub expr: Expr,
    /// The expression of the spec it was formed from (an element's extension, position or
    /// height; an `[energies]` string), where errors about the term point.
    pub origin: Location,
}

/// A force doing virtual work along a displacement: `Q_i += force · ∂along/∂q_i`.
#[derive(Clone, Debug)]
pub struct Actuator {
    /// Label for reports.
    pub name: String,
    /// Where its `force` is written.
    pub origin: Location,
    /// The force (in inputs, usually one control).
    pub force: Expr,
    /// The displacement along which it acts.
    pub along: Expr,
}

/// A named spring or damper, kept for the metrics of a simulation (suspension travel, tyre
/// load) next to the energy term it contributes.
#[derive(Clone, Debug)]
pub struct ElasticElement {
    /// Label (the element's `name`, or `spring N` / `damper N`).
    pub name: String,
    /// Whether it is a damper (else a spring).
    pub is_damper: bool,
    /// Stiffness or damping coefficient.
    pub coefficient: Expr,
    /// The extension.
    pub extension: Expr,
    /// The role the spec declares for it (`role = "suspension" | "tyre"`), if any.
    pub role: Option<crate::spec::schema::ElementRole>,
}

/// A performance or measured output.
#[derive(Clone, Debug)]
pub struct OutputInfo {
    /// Name as in the spec.
    pub name: String,
    /// Its expression.
    pub expr: Expr,
    /// Unit, free text.
    pub unit: String,
    /// Description, free text (may be empty).
    pub description: String,
    /// Where its expression is written.
    pub location: Location,
}

/// A model: symbols, energy terms, generalized forces and outputs, all symbolic.
#[derive(Clone, Debug)]
pub struct Model {
    /// Identifier of the model (prefix of generated code).
    pub name: String,
    /// Free text.
    pub description: String,
    /// All symbols.
    pub table: SymbolTable,
    /// Parameters in spec order.
    pub parameters: Vec<ParameterInfo>,
    /// Generalized coordinates q, in state order.
    pub coordinates: Vec<VariableInfo>,
    /// Control inputs u.
    pub controls: Vec<VariableInfo>,
    /// Disturbance inputs d.
    pub disturbances: Vec<VariableInfo>,
    /// Definitions in spec order.
    pub definitions: Vec<Symbol>,
    /// Terms of the kinetic energy T.
    pub kinetic: Vec<Term>,
    /// Terms of the potential energy V.
    pub potential: Vec<Term>,
    /// Terms of the Rayleigh dissipation function D.
    pub dissipation: Vec<Term>,
    /// Forces acting along displacements.
    pub actuators: Vec<Actuator>,
    /// Raw generalized forces, by coordinate index.
    pub raw_forces: Vec<(usize, Term)>,
    /// The springs, then the dampers, with their names.
    pub elements: Vec<ElasticElement>,
    /// Performance outputs z.
    pub performance_outputs: Vec<OutputInfo>,
    /// Measured outputs y.
    pub measured_outputs: Vec<OutputInfo>,
    /// Parameter value by symbol id (`None` for other symbols).
    parameter_values: Vec<Option<f64>>,
    /// Coordinate index by symbol id (`None` for other symbols).
    coordinate_index: Vec<Option<usize>>,
}

impl Model {
    /// Builds the model of a validated spec: declares every symbol, parses every expression
    /// (errors point at the character in the spec file) and forms the energy terms.
    pub fn from_spec(spec: &Spec) -> Result<Model, ModelError> {
        let file = &spec.file;
        let mut table = SymbolTable::new();
        let declare = |name: &Spanned, kind: SymbolKind, table: &mut SymbolTable| {
            table.declare(name.get_ref(), kind).map_err(|e| {
                ModelError::Spec(SpecError::at(
                    spec.location(name.span().start),
                    e.to_string(),
                ))
            })
        };
        type Spanned = toml::Spanned<String>;
        let variables =
            |list: &[crate::spec::schema::VariableDeclaration], kind, table: &mut SymbolTable| {
                list.iter()
                    .map(|v| {
                        Ok(VariableInfo {
                            symbol: declare(&v.name, kind, table)?,
                            name: v.name.get_ref().clone(),
                            location: spec.location(v.name.span().start),
                            unit: v.unit.clone(),
                            description: v.description.clone(),
                        })
                    })
                    .collect::<Result<Vec<_>, ModelError>>()
            };
        // Parameters first: their lower ids make products print as `k_s*z1`, not `z1*k_s`.
        let mut parameters = Vec::new();
        for (name, parameter) in &file.parameters {
            parameters.push(ParameterInfo {
                symbol: declare(name, SymbolKind::Parameter, &mut table)?,
                name: name.get_ref().clone(),
                value: *parameter.value.get_ref(),
                unit: parameter.unit.clone(),
                description: parameter.description.clone(),
            });
        }

        let coordinates = variables(&file.coordinates, SymbolKind::Coordinate, &mut table)?;
        let controls = variables(&file.controls, SymbolKind::Control, &mut table)?;
        let disturbance_variables: Vec<_> =
            file.disturbances.iter().map(|d| d.variable()).collect();
        let disturbances = variables(&disturbance_variables, SymbolKind::Disturbance, &mut table)?;
        let mut definitions = Vec::new();
        for name in file.definitions.keys() {
            definitions.push(declare(name, SymbolKind::Definition, &mut table)?);
        }
        // Definition bodies may refer to each other in any order; cycles are errors, and so is
        // nesting deeper than MAX_DEFINITION_DEPTH (it would exhaust the stack later).
        let mut bodies = Vec::with_capacity(definitions.len());
        for text in file.definitions.values() {
            bodies.push(parse_expr(spec, text, &table)?);
        }
        let names: Vec<&toml::Spanned<String>> = file.definitions.keys().collect();
        check_definition_nesting(&table, &definitions, &bodies).map_err(|(index, message)| {
            ModelError::Spec(SpecError::at(
                spec.location(names[index].span().start),
                message,
            ))
        })?;
        for ((name, body), symbol) in names.iter().zip(bodies).zip(&definitions) {
            table.define(*symbol, body).map_err(|e| {
                ModelError::Spec(SpecError::at(
                    spec.location(name.span().start),
                    e.to_string(),
                ))
            })?;
        }
        // Each definition within the engine's budgets once the definitions inside it are
        // substituted (a chain that doubles at every link stops at the first link too large).
        for (name, symbol) in names.iter().zip(&definitions) {
            table
                .expand_definitions_within_budget(&Expr::symbol(*symbol))
                .map_err(|why| {
                    ModelError::Spec(SpecError::at(
                        spec.location(name.span().start),
                        format!("definition `{}` is too large: {why}", name.get_ref()),
                    ))
                })?;
        }

        let mut builder = EnergyBuilder {
            spec,
            table: &table,
            kinetic: vec![],
            potential: vec![],
            dissipation: vec![],
        };
        for m in &file.masses {
            let (mass, position) = (
                builder.coefficient(&m.mass, "mass", Sign::Positive)?,
                builder.parse(&m.position)?,
            );
            let term = builder.term(half_square_rate(&mass, &position, &table), &m.position)?;
            builder.kinetic.push(term);
        }
        for i in &file.inertias {
            let (inertia, angle) = (
                builder.coefficient(&i.inertia, "inertia", Sign::Positive)?,
                builder.parse(&i.angle)?,
            );
            let term = builder.term(half_square_rate(&inertia, &angle, &table), &i.angle)?;
            builder.kinetic.push(term);
        }
        for s in &file.springs {
            let (k, extension) = (
                builder.coefficient(&s.stiffness, "stiffness", Sign::NonNegative)?,
                builder.parse(&s.extension)?,
            );
            let energy = Expr::product([Expr::rational(1, 2), k, extension.powi(2)]);
            let term = builder.term(energy, &s.extension)?;
            builder.potential.push(term);
        }
        for g in &file.gravity {
            let (mass, height) = (
                builder.coefficient(&g.mass, "mass", Sign::Positive)?,
                builder.parse(&g.height)?,
            );
            let acceleration = match &g.g {
                Some(text) => builder.parse(text)?,
                None => match table.lookup("g") {
                    Some(symbol) if table.kind(symbol) == SymbolKind::Parameter => {
                        Expr::symbol(symbol)
                    }
                    _ => {
                        return Err(ModelError::Spec(SpecError::at(
                            spec.location(g.mass.span().start),
                            "gravity needs the gravitational acceleration; expected a parameter named `g` \
                             or `g = \"...\"` in this [[gravity]] table",
                        )));
                    }
                },
            };
            let term = builder.term(Expr::product([mass, acceleration, height]), &g.height)?;
            builder.potential.push(term);
        }
        for d in &file.dampers {
            let (c, extension) = (
                builder.coefficient(&d.damping, "damping", Sign::NonNegative)?,
                builder.parse(&d.extension)?,
            );
            let term = builder.term(half_square_rate(&c, &extension, &table), &d.extension)?;
            builder.dissipation.push(term);
        }
        if let Some(raw) = &file.energies {
            for (text, target) in [
                (&raw.kinetic, 0),
                (&raw.potential, 1),
                (&raw.dissipation, 2),
            ] {
                let Some(text) = text else { continue };
                let whole = builder.parse(text)?;
                builder.term(whole.clone(), text)?;
                let origin = spec.location(text.span().start);
                let terms = whole.terms().into_iter().map(|(c, t)| Term {
                    expr: t.scale(c),
                    origin: origin.clone(),
                });
                match target {
                    0 => builder.kinetic.extend(terms),
                    1 => builder.potential.extend(terms),
                    _ => builder.dissipation.extend(terms),
                }
            }
        }
        let mut actuators = Vec::new();
        for (index, a) in file.actuators.iter().enumerate() {
            let (force, along) = (builder.parse(&a.force)?, builder.parse(&a.along)?);
            builder.term(&force * &along, &a.force)?;
            actuators.push(Actuator {
                name: a
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("actuator {}", index + 1)),
                origin: spec.location(a.force.span().start),
                force,
                along,
            });
        }
        let mut raw_forces = Vec::new();
        for (name, text) in &file.generalized_forces {
            let index = coordinates
                .iter()
                .position(|c| &c.name == name.get_ref())
                .ok_or_else(|| {
                    ModelError::Spec(SpecError::at(
                        spec.location(name.span().start),
                        format!(
                            "`{}` is not a coordinate; expected a coordinate name",
                            name.get_ref()
                        ),
                    ))
                })?;
            let force = builder.parse(text)?;
            raw_forces.push((index, builder.term(force, text)?));
        }
        let outputs =
            |list: &[crate::spec::schema::Output]| -> Result<Vec<OutputInfo>, ModelError> {
                list.iter()
                .map(|o| {
                    let expr = builder.parse(&o.expr)?;
                    let varies = table.expand_definitions(&expr).atoms().iter().any(|a| table.kind(a.symbol).varies_in_time());
                    if !varies {
                        return Err(ModelError::Spec(SpecError::at(
                            spec.location(o.expr.span().start),
                            format!(
                                "output `{}` does not depend on any coordinate or input; expected an expression \
                                 in the coordinates, their derivatives or the inputs",
                                o.name.get_ref()
                            ),
                        )));
                    }
                    check_output_orders(&table, &expr).map_err(|message| {
                        ModelError::Spec(SpecError::at(
                            spec.location(o.expr.span().start),
                            format!("output `{}` {message}", o.name.get_ref()),
                        ))
                    })?;
                    Ok(OutputInfo {
                        name: o.name.get_ref().clone(),
                        expr,
                        unit: o.unit.clone(),
                        description: o.description.clone(),
                        location: spec.location(o.expr.span().start),
                    })
                })
                .collect()
            };
        let elements = elastic_elements(spec, &table)?;
        let performance_outputs = outputs(&file.performance_outputs)?;
        let measured_outputs = outputs(&file.measured_outputs)?;
        let EnergyBuilder {
            kinetic,
            potential,
            dissipation,
            ..
        } = builder;
        let mut parameter_values = vec![None; table.len()];
        for p in &parameters {
            parameter_values[p.symbol.0 as usize] = Some(p.value);
        }
        let mut coordinate_index = vec![None; table.len()];
        for (i, c) in coordinates.iter().enumerate() {
            coordinate_index[c.symbol.0 as usize] = Some(i);
        }
        Ok(Model {
            parameter_values,
            coordinate_index,
            name: file.model.name.get_ref().clone(),
            description: file.model.description.clone(),
            table: table.clone(),
            parameters,
            coordinates,
            controls,
            disturbances,
            definitions,
            kinetic,
            potential,
            dissipation,
            actuators,
            raw_forces,
            elements,
            performance_outputs,
            measured_outputs,
        })
    }

    /// T as one expression.
    pub fn kinetic_energy(&self) -> Expr {
        Expr::sum(self.kinetic.iter().map(|t| t.expr.clone()))
    }

    /// V as one expression.
    pub fn potential_energy(&self) -> Expr {
        Expr::sum(self.potential.iter().map(|t| t.expr.clone()))
    }

    /// D as one expression.
    pub fn dissipation_function(&self) -> Expr {
        Expr::sum(self.dissipation.iter().map(|t| t.expr.clone()))
    }

    /// The value of a parameter symbol.
    pub fn parameter_value(&self, symbol: Symbol) -> Option<f64> {
        self.parameters
            .iter()
            .find(|p| p.symbol == symbol)
            .map(|p| p.value)
    }

    /// Numeric value of `e` with the parameters' values, definitions expanded, and every other
    /// atom given by `state` (e.g. the operating point).
    pub fn evaluate(&self, e: &Expr, state: &dyn Fn(Atom) -> f64) -> f64 {
        self.evaluate_expanded(&self.table.expand_definitions(e), state)
    }

    /// [`evaluate`](Self::evaluate) for an expression whose definitions are already expanded.
    pub fn evaluate_expanded(&self, e: &Expr, state: &dyn Fn(Atom) -> f64) -> f64 {
        e.eval(&|a| match self
            .parameter_values
            .get(a.symbol.0 as usize)
            .copied()
            .flatten()
        {
            Some(v) if a.order == 0 => v,
            Some(_) => 0.0,
            None => state(a),
        })
    }

    /// The index of the coordinate an atom is (at any derivative order), if it is one.
    pub fn coordinate_index(&self, atom: Atom) -> Option<usize> {
        self.coordinate_index
            .get(atom.symbol.0 as usize)
            .copied()
            .flatten()
    }

    /// The coordinates (by index) an expression depends on, through definitions, at any
    /// derivative order.
    pub fn coordinates_in(&self, e: &Expr) -> BTreeSet<usize> {
        self.table
            .expand_definitions(e)
            .atoms()
            .into_iter()
            .filter_map(|a| self.coordinate_index(a))
            .collect()
    }

    /// Prints in the spec's expression language.
    pub fn text(&self, e: &Expr) -> String {
        expr::print(e, &self.table, &expr::Text)
    }

    /// Prints as LaTeX.
    pub fn latex(&self, e: &Expr) -> String {
        expr::print(e, &self.table, &expr::Latex)
    }

    /// Prints a side of an equation of motion in reading order (see `reading_order`).
    pub fn equation_side(&self, e: &Expr, dialect: &dyn expr::Dialect) -> String {
        reading_order(e, &self.table, dialect)
    }
}

/// Prints a sum in the order equations of motion are read, like eq. 16–23: acceleration terms,
/// then velocity terms, then displacement terms, then constants (gravity); the canonical order
/// within each group.
pub(crate) fn reading_order(e: &Expr, table: &SymbolTable, dialect: &dyn expr::Dialect) -> String {
    let mut pieces = e.terms();
    // The key expands the term's definitions: computed once per term, not at every comparison
    // (the cached sort is stable too, so the order is the same).
    pieces.sort_by_cached_key(|(_, term)| {
        let highest = table
            .expand_definitions(term)
            .atoms()
            .iter()
            .filter(|a| table.kind(a.symbol).varies_in_time())
            .map(|a| a.order)
            .max();
        match highest {
            Some(order) => (u8::MAX - order, 0),
            None => (u8::MAX, 1),
        }
    });
    expr::print_terms(&pieces, table, dialect)
}

/// How deeply definitions may refer to definitions (`a = b + 1`, `b = c + 1`, …).
pub(crate) const MAX_DEFINITION_DEPTH: usize = 100;

/// Finds a cycle among the definitions (or the aliases of a reference file), or a chain deeper
/// than [`MAX_DEFINITION_DEPTH`], without recursion; the error names the index of the
/// definition to point at. Gives each definition's depth (1 for a body without definitions).
pub(crate) fn check_definition_nesting(
    table: &SymbolTable,
    definitions: &[Symbol],
    bodies: &[Expr],
) -> Result<Vec<usize>, (usize, String)> {
    let index_of = |s: Symbol| definitions.iter().position(|d| *d == s);
    let uses: Vec<Vec<usize>> = bodies
        .iter()
        .map(|b| {
            b.atoms()
                .into_iter()
                .filter_map(|a| index_of(a.symbol))
                .collect()
        })
        .collect();
    // Iterative depth-first search: 0 unvisited, 1 on the stack, 2 done (with its depth).
    let mut state = vec![0u8; definitions.len()];
    let mut depth = vec![0usize; definitions.len()];
    for root in 0..definitions.len() {
        if state[root] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        state[root] = 1;
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            if let Some(&child) = uses[node].get(*next) {
                *next += 1;
                match state[child] {
                    0 => {
                        state[child] = 1;
                        stack.push((child, 0));
                    }
                    1 => {
                        let start = stack.iter().position(|(n, _)| *n == child).unwrap_or(0);
                        let mut path: Vec<&str> = stack[start..]
                            .iter()
                            .map(|(n, _)| table.name(definitions[*n]))
                            .collect();
                        path.push(table.name(definitions[child]));
                        return Err((
                            child,
                            format!("circular definitions: {}", path.join(" -> ")),
                        ));
                    }
                    _ => {}
                }
            } else {
                depth[node] = 1 + uses[node].iter().map(|c| depth[*c]).max().unwrap_or(0);
                if depth[node] > MAX_DEFINITION_DEPTH {
                    return Err((
                        node,
                        format!(
                            "definitions nested {} deep here; expected at most {MAX_DEFINITION_DEPTH} levels of definitions referring to definitions",
                            depth[node]
                        ),
                    ));
                }
                state[node] = 2;
                stack.pop();
            }
        }
    }
    Ok(depth)
}

/// `½ · coefficient · (d/dt s)²`.
fn half_square_rate(coefficient: &Expr, s: &Expr, table: &SymbolTable) -> Expr {
    Expr::product([
        Expr::rational(1, 2),
        coefficient.clone(),
        time_derivative(s, table).powi(2),
    ])
}

struct EnergyBuilder<'a> {
    spec: &'a Spec,
    table: &'a SymbolTable,
    kinetic: Vec<Term>,
    potential: Vec<Term>,
    dissipation: Vec<Term>,
}

/// The sign physics requires of an element's coefficient.
#[derive(Clone, Copy, PartialEq)]
enum Sign {
    /// Masses and inertias.
    Positive,
    /// Stiffnesses and damping coefficients (zero allowed, e.g. c_t = 0 in Table 1).
    NonNegative,
}

impl EnergyBuilder<'_> {
    /// Parses a spec expression and checks it against the engine's budgets.
    fn parse(&self, text: &ExprText) -> Result<Expr, ModelError> {
        let e = parse_expr(self.spec, text, self.table)?;
        self.within_budget(&e, text)?;
        Ok(e)
    }

    /// A term formed from the expression `text` (an element's energy, a force's virtual work),
    /// checked against the engine's budgets: the equations of motion multiply out terms like
    /// it, so one too large to multiply out is reported here, at the expression it grew from.
    fn term(&self, expr: Expr, text: &ExprText) -> Result<Term, ModelError> {
        self.within_budget(&expr, text)?;
        Ok(Term {
            expr,
            origin: self.spec.location(text.span().start),
        })
    }

    fn within_budget(&self, e: &Expr, text: &ExprText) -> Result<(), ModelError> {
        self.table
            .expand_definitions_within_budget(e)
            .and_then(|expanded| expanded.check_expansion())
            .map_err(|why: Overgrown| {
                ModelError::Spec(SpecError::at(
                    self.spec.location(text.span().start),
                    format!("`{}` is too large: {why}", abbreviated(text.get_ref())),
                ))
            })
    }

    /// Parses an element's coefficient and checks its value with the parameters' values, so a
    /// negative stiffness or a zero mass is reported where it is written.
    fn coefficient(&self, text: &ExprText, what: &str, sign: Sign) -> Result<Expr, ModelError> {
        let e = self.parse(text)?;
        let expanded = self.table.expand_definitions(&e);
        let atoms = expanded.atoms();
        let mut values = Vec::with_capacity(atoms.len());
        for atom in &atoms {
            let value = self
                .spec
                .file
                .parameters
                .get(self.table.name(atom.symbol))
                .filter(|_| atom.order == 0);
            match value {
                Some(p) => values.push((*atom, *p.value.get_ref())),
                // Depends on the motion: nothing to check statically.
                None => return Ok(e),
            }
        }
        let value = expanded.eval(&|a| {
            values
                .iter()
                .find(|(b, _)| *b == a)
                .map_or(f64::NAN, |(_, v)| *v)
        });
        let fine = match sign {
            Sign::Positive => value > 0.0,
            Sign::NonNegative => value >= 0.0,
        };
        if fine {
            return Ok(e);
        }
        let expected = if sign == Sign::Positive {
            "a positive value"
        } else {
            "a value ≥ 0"
        };
        Err(ModelError::Spec(SpecError::at(
            self.spec.location(text.span().start),
            format!(
                "the {what} `{}` has the value {value}; expected {expected}",
                text.get_ref()
            ),
        )))
    }
}

/// An expression's text for a message, cut after 60 characters.
fn abbreviated(text: &str) -> String {
    let mut chars = text.chars();
    let head: String = chars.by_ref().take(60).collect();
    if chars.next().is_some() {
        format!("{head}…")
    } else {
        head
    }
}

/// The highest time derivative of a symbol of this kind the state-space form can carry: q̈
/// for coordinates (resolved through the equations of motion), ḋ for disturbances, the
/// controls, parameters and the rest only themselves.
pub(crate) fn highest_state_space_order(kind: SymbolKind) -> u8 {
    match kind {
        SymbolKind::Coordinate => 2,
        SymbolKind::Disturbance => 1,
        SymbolKind::Parameter
        | SymbolKind::Control
        | SymbolKind::Definition
        | SymbolKind::Variable => 0,
    }
}

/// The derivative orders an output may use: coordinates up to q̈ (resolved through the
/// equations of motion), disturbances up to ḋ, the controls and parameters themselves.
/// Anything higher would be linearized as zero, silently (the state-space form has no such
/// inputs), so it is an error, as it is in the equations of motion.
fn check_output_orders(table: &SymbolTable, e: &Expr) -> Result<(), String> {
    for atom in table.expand_definitions(e).atoms() {
        let kind = table.kind(atom.symbol);
        let limit = highest_state_space_order(kind);
        if atom.order > limit {
            return Err(format!(
                "uses the derivative of order {} of the {} `{}`; expected at most order {limit} \
                 (outputs are linear in q, q̇, q̈, u, d and ḋ)",
                atom.order,
                kind.noun(),
                table.name(atom.symbol)
            ));
        }
    }
    Ok(())
}

/// Parses an expression string of the spec; an error points at the character in the file.
pub(crate) fn parse_expr(
    spec: &Spec,
    text: &ExprText,
    table: &SymbolTable,
) -> Result<Expr, ModelError> {
    parse_located(&spec.source, text, table).map_err(ModelError::Spec)
}

/// Parses an expression string of any spec-like file, locating errors in `source`.
pub(crate) fn parse_located(
    source: &crate::spec::SourceText,
    text: &ExprText,
    table: &SymbolTable,
) -> Result<Expr, SpecError> {
    parse(text.get_ref(), table).map_err(|e| {
        let offset = source.offset_in_string(text.span(), e.position);
        SpecError::at(source.location(offset), e.message)
    })
}

/// The named springs, then the dampers (already checked when forming the energy terms).
fn elastic_elements(spec: &Spec, table: &SymbolTable) -> Result<Vec<ElasticElement>, ModelError> {
    let file = &spec.file;
    let springs = file.springs.iter().enumerate().map(|(i, s)| {
        (
            s.name.clone(),
            format!("spring {}", i + 1),
            false,
            &s.stiffness,
            &s.extension,
            s.role.as_ref().map(|r| *r.get_ref()),
        )
    });
    let dampers = file.dampers.iter().enumerate().map(|(i, d)| {
        (
            d.name.clone(),
            format!("damper {}", i + 1),
            true,
            &d.damping,
            &d.extension,
            d.role.as_ref().map(|r| *r.get_ref()),
        )
    });
    springs
        .chain(dampers)
        .map(
            |(name, fallback, is_damper, coefficient, extension, role)| {
                Ok(ElasticElement {
                    name: name.unwrap_or(fallback),
                    is_damper,
                    coefficient: parse_expr(spec, coefficient, table)?,
                    extension: parse_expr(spec, extension, table)?,
                    role,
                })
            },
        )
        .collect()
}
