//! Property-based tests of the mechanics phases on random lumped systems.
//!
//! Each case is a spec written as TOML text, the way a user writes one: 1 to 6 point masses
//! `x1..xN`, optionally a rigid bar with heave `z_b` and pitch `theta` whose two attachment
//! points are `z_b + a_F*theta` and `z_b - a_R*theta`, springs and dampers between random pairs
//! of attachment points and from points to the ground or to a road input `zr1`, `zr2`,
//! actuators between random pairs, and gravity on random bodies. Stiffness, damping, masses and
//! inertias are log-uniform over three or four decades.
//!
//! The test keeps its own description of the system ([`System`]) and computes from it, by hand
//! and independently of ridegen, what the derivation must give: the matrices of the assembled
//! elements, the gravity load, whether a static equilibrium exists. The properties:
//!
//! 0. the matrices M, C, K, F, G, G_rate are those of the elements assembled by the test;
//! 1. M is symmetric positive definite, K and C symmetric positive semidefinite;
//! 2. T, D and the change of V about the equilibrium are the quadratic forms of M, C and K;
//! 3. K q₀ balances the gravity load, or, when some loaded body hangs free, the derivation
//!    fails with [`ModelError::NoEquilibrium`];
//! 4. A, B, E are the first-order form of M, C, K, F, G computed here with nalgebra, and a
//!    system whose every point is held by a spring and a damper is asymptotically stable;
//! 5. a left/right-symmetric full car does not roll under a symmetric road input, and does
//!    under an antisymmetric one;
//! 6. deriving the same spec twice gives identical symbolic and bit-identical numeric results.

use crate::support::try_derive_text;
use nalgebra::{Cholesky, DMatrix, DVector, SymmetricEigen};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use ridegen::expr::{Atom, Symbol};
use ridegen::mechanics::{Derivation, ModelError, SymbolicMatrix};
use std::fmt::Write as _;

// ------------------------------------------------------------------------------------------
// The random system and its spec text
// ------------------------------------------------------------------------------------------

/// The far end of a two-point element (spring, damper, actuator).
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    /// Another attachment point (an index into the nodes).
    Node(usize),
    /// The fixed ground.
    Ground,
    /// A road input `zr{r+1}`.
    Road(usize),
}

/// A spring or damper between node `from` and `to`, with extension `from - to` (or its negative
/// when `flip`).
#[derive(Clone, Debug)]
struct Link {
    value: f64,
    from: usize,
    to: End,
    flip: bool,
}

/// A rigid bar with heave `z_b` (at its centre of mass) and pitch `theta`; springs attach at
/// the front point `z_b + a_F*theta` and the rear point `z_b - a_R*theta`.
#[derive(Clone, Debug)]
struct Bar {
    mass: f64,
    inertia: f64,
    arm_front: f64,
    arm_rear: f64,
    /// Lever arms written as numbers in the expressions instead of as parameters.
    literal_arms: bool,
    /// Attachment points named in `[definitions]` instead of written out.
    points_as_definitions: bool,
    /// Point masses carried at the front and rear points (they make M non-diagonal).
    end_masses: [Option<f64>; 2],
}

/// A random lumped system.
///
/// Coordinates: `x1..xN` (indices `0..N`), then `z_b`, `theta` (`N`, `N+1`) with a bar.
/// Nodes (attachment points): the point masses `0..N`, then the bar's front and rear points
/// (`N`, `N+1`). Bodies (what gravity acts on): the point masses `0..N`, then the bar (`N`).
#[derive(Clone, Debug)]
struct System {
    masses: Vec<f64>,
    bar: Option<Bar>,
    roads: usize,
    springs: Vec<Link>,
    dampers: Vec<Link>,
    /// An actuator force `u{j+1}` acting along `node - end`.
    actuators: Vec<(usize, End)>,
    /// Bodies with gravity.
    gravity: Vec<usize>,
    g: f64,
    /// Heights are the coordinates (z upwards) or their negatives (z downwards).
    heights_up: bool,
}

impl System {
    fn points(&self) -> usize {
        self.masses.len()
    }

    fn coordinates(&self) -> usize {
        self.points() + if self.bar.is_some() { 2 } else { 0 }
    }

    fn nodes(&self) -> usize {
        self.coordinates()
    }

    /// The node as a linear combination of the coordinates.
    fn node_vector(&self, node: usize) -> DVector<f64> {
        let n = self.coordinates();
        let mut v = DVector::zeros(n);
        let p = self.points();
        match (&self.bar, node) {
            (_, i) if i < p => v[i] = 1.0,
            (Some(bar), i) => {
                v[p] = 1.0;
                v[p + 1] = if i == p { bar.arm_front } else { -bar.arm_rear };
            }
            (None, _) => unreachable!("node {node} without a bar"),
        }
        v
    }

    /// The node as spec text.
    fn node_text(&self, node: usize) -> String {
        let p = self.points();
        if node < p {
            return format!("x{}", node + 1);
        }
        let bar = self.bar.as_ref().expect("bar node");
        let front = node == p;
        if bar.points_as_definitions {
            return if front { "p_F" } else { "p_R" }.to_string();
        }
        bar_point(bar, front)
    }

    /// Extension of a two-point element: its coefficients on the coordinates and on the roads.
    fn extension(&self, from: usize, to: End, flip: bool) -> (DVector<f64>, DVector<f64>) {
        let sign = if flip { -1.0 } else { 1.0 };
        let mut q = self.node_vector(from);
        let mut d = DVector::zeros(self.roads);
        match to {
            End::Node(b) => q -= self.node_vector(b),
            End::Ground => {}
            End::Road(r) => d[r] = -1.0,
        }
        (q * sign, d * sign)
    }

    fn extension_text(&self, from: usize, to: End, flip: bool) -> String {
        let a = self.node_text(from);
        let b = match to {
            End::Node(b) => self.node_text(b),
            End::Ground => return if flip { format!("-({a})") } else { a },
            End::Road(r) => format!("zr{}", r + 1),
        };
        let wrap = |s: &str| {
            if s.contains(' ') {
                format!("({s})")
            } else {
                s.to_string()
            }
        };
        if flip {
            format!("{b} - {}", wrap(&a))
        } else {
            format!("{a} - {}", wrap(&b))
        }
    }

    /// The nodes a body's weight loads (in the node coordinates of the springs).
    fn body_nodes(&self, body: usize) -> Vec<usize> {
        if body < self.points() {
            vec![body]
        } else {
            vec![self.points(), self.points() + 1]
        }
    }

    /// Bodies whose weight some chain of springs carries to the ground or a road.
    ///
    /// In the node coordinates (point masses and the bar's two attachment points, an invertible
    /// change of the bar's coordinates) every spring joins two nodes or a node and the ground,
    /// so K is a weighted graph Laplacian: its null space is spanned by the indicator vectors
    /// of the spring-connected components that do not reach the ground. All weights act
    /// downwards (the bar's on both of its points, with positive shares), so the load is in the
    /// range of K exactly when every loaded node is in the ground's component.
    fn supported(&self) -> Vec<bool> {
        let nn = self.nodes();
        let ground = nn;
        let mut parent: Vec<usize> = (0..=nn).collect();
        fn find(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for s in &self.springs {
            let other = match s.to {
                End::Node(b) => b,
                End::Ground | End::Road(_) => ground,
            };
            let (a, b) = (find(&mut parent, s.from), find(&mut parent, other));
            parent[a] = b;
        }
        let root = find(&mut parent, ground);
        let bodies = self.points() + usize::from(self.bar.is_some());
        (0..bodies)
            .map(|body| {
                self.body_nodes(body)
                    .into_iter()
                    .all(|node| find(&mut parent, node) == root)
            })
            .collect()
    }

    /// Whether every body with gravity is supported, i.e. a static equilibrium exists.
    fn has_equilibrium(&self) -> bool {
        let supported = self.supported();
        self.gravity.iter().all(|b| supported[*b])
    }

    /// The same system with gravity only on the supported bodies.
    fn with_supported_gravity(mut self) -> System {
        let supported = self.supported();
        self.gravity.retain(|b| supported[*b]);
        self
    }

    /// The spec file.
    fn spec(&self) -> String {
        let mut t = String::new();
        let p = self.points();
        let _ = writeln!(t, "[model]\nname = \"random_lumped\"\n\n[parameters]");
        for (i, m) in self.masses.iter().enumerate() {
            let _ = writeln!(t, "m_{} = {{ value = {m:?}, positive = true }}", i + 1);
        }
        if let Some(bar) = &self.bar {
            let _ = writeln!(t, "m_b = {{ value = {:?}, positive = true }}", bar.mass);
            let _ = writeln!(t, "I_b = {{ value = {:?}, positive = true }}", bar.inertia);
            let _ = writeln!(t, "a_F = {{ value = {:?}, unit = \"m\" }}", bar.arm_front);
            let _ = writeln!(t, "a_R = {{ value = {:?}, unit = \"m\" }}", bar.arm_rear);
            for (name, m) in ["m_F", "m_R"].iter().zip(&bar.end_masses) {
                if let Some(m) = m {
                    let _ = writeln!(t, "{name} = {{ value = {m:?} }}");
                }
            }
        }
        for (i, s) in self.springs.iter().enumerate() {
            let _ = writeln!(
                t,
                "k_{} = {{ value = {:?}, unit = \"N/m\" }}",
                i + 1,
                s.value
            );
        }
        for (i, c) in self.dampers.iter().enumerate() {
            let _ = writeln!(t, "c_{} = {{ value = {:?} }}", i + 1, c.value);
        }
        let _ = writeln!(t, "g = {{ value = {:?} }}", self.g);
        for i in 0..p {
            let _ = writeln!(t, "\n[[coordinates]]\nname = \"x{}\"", i + 1);
        }
        if self.bar.is_some() {
            let _ = writeln!(t, "\n[[coordinates]]\nname = \"z_b\"");
            let _ = writeln!(t, "\n[[coordinates]]\nname = \"theta\"\nunit = \"rad\"");
        }
        for j in 0..self.actuators.len() {
            let _ = writeln!(t, "\n[[controls]]\nname = \"u{}\"", j + 1);
        }
        for r in 0..self.roads {
            let _ = writeln!(t, "\n[[disturbances]]\nname = \"zr{}\"", r + 1);
        }
        if let Some(bar) = &self.bar
            && bar.points_as_definitions
        {
            let _ = writeln!(t, "\n[definitions]");
            let _ = writeln!(t, "p_F = \"{}\"", bar_point(bar, true));
            let _ = writeln!(t, "p_R = \"{}\"", bar_point(bar, false));
        }
        for i in 0..p {
            let _ = writeln!(
                t,
                "\n[[masses]]\nmass = \"m_{}\"\nposition = \"x{}\"",
                i + 1,
                i + 1
            );
        }
        if let Some(bar) = &self.bar {
            let _ = writeln!(t, "\n[[masses]]\nmass = \"m_b\"\nposition = \"z_b\"");
            let _ = writeln!(t, "\n[[inertias]]\ninertia = \"I_b\"\nangle = \"theta\"");
            for (k, (name, m)) in ["m_F", "m_R"].iter().zip(&bar.end_masses).enumerate() {
                if m.is_some() {
                    let position = self.node_text(p + k);
                    let _ = writeln!(
                        t,
                        "\n[[masses]]\nmass = \"{name}\"\nposition = \"{position}\""
                    );
                }
            }
        }
        for (i, s) in self.springs.iter().enumerate() {
            let extension = self.extension_text(s.from, s.to, s.flip);
            let _ = writeln!(
                t,
                "\n[[springs]]\nstiffness = \"k_{}\"\nextension = \"{extension}\"",
                i + 1
            );
        }
        for (i, c) in self.dampers.iter().enumerate() {
            let extension = self.extension_text(c.from, c.to, c.flip);
            let _ = writeln!(
                t,
                "\n[[dampers]]\ndamping = \"c_{}\"\nextension = \"{extension}\"",
                i + 1
            );
        }
        for (j, (from, to)) in self.actuators.iter().enumerate() {
            let along = self.extension_text(*from, *to, false);
            let _ = writeln!(
                t,
                "\n[[actuators]]\nforce = \"u{}\"\nalong = \"{along}\"",
                j + 1
            );
        }
        let sign = if self.heights_up { "" } else { "-" };
        for body in &self.gravity {
            let (mass, height) = if *body < p {
                (format!("m_{}", body + 1), format!("{sign}x{}", body + 1))
            } else {
                ("m_b".to_string(), format!("{sign}z_b"))
            };
            let _ = writeln!(t, "\n[[gravity]]\nmass = \"{mass}\"\nheight = \"{height}\"");
        }
        t
    }

    // --- what the derivation must give, assembled by hand ---

    fn mass_matrix(&self) -> DMatrix<f64> {
        let n = self.coordinates();
        let mut m = DMatrix::zeros(n, n);
        for (i, mass) in self.masses.iter().enumerate() {
            m[(i, i)] += mass;
        }
        if let Some(bar) = &self.bar {
            let p = self.points();
            m[(p, p)] += bar.mass;
            m[(p + 1, p + 1)] += bar.inertia;
            for (k, mass) in bar.end_masses.iter().enumerate() {
                if let Some(mass) = mass {
                    let v = self.node_vector(p + k);
                    m += &v * v.transpose() * *mass;
                }
            }
        }
        m
    }

    /// `(Σ c·b_q·b_qᵀ, −Σ c·b_q·b_dᵀ)` of springs or dampers: the matrix on q (or q̇) and the
    /// input matrix of the roads (or their rates).
    fn assemble(&self, links: &[Link]) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.coordinates();
        let mut on_q = DMatrix::zeros(n, n);
        let mut input = DMatrix::zeros(n, self.roads);
        for l in links {
            let (q, d) = self.extension(l.from, l.to, l.flip);
            on_q += &q * q.transpose() * l.value;
            input -= &q * d.transpose() * l.value;
        }
        (on_q, input)
    }

    /// F: actuator `j` adds `∂(along)/∂q` to column `j`.
    fn control_matrix(&self) -> DMatrix<f64> {
        let mut f = DMatrix::zeros(self.coordinates(), self.actuators.len());
        for (j, (from, to)) in self.actuators.iter().enumerate() {
            f.set_column(j, &self.extension(*from, *to, false).0);
        }
        f
    }

    /// The static load: `−∂(Σ m·g·h)/∂q`, the constant force gravity puts on each coordinate.
    fn gravity_load(&self) -> DVector<f64> {
        let mut load = DVector::zeros(self.coordinates());
        let up = if self.heights_up { 1.0 } else { -1.0 };
        for body in &self.gravity {
            let (index, mass) = match &self.bar {
                Some(bar) if *body == self.points() => (self.points(), bar.mass),
                _ => (*body, self.masses[*body]),
            };
            load[index] -= up * mass * self.g;
        }
        load
    }
}

/// `z_b + a_F*theta` or `z_b - a_R*theta`, with the arm a parameter or a number.
fn bar_point(bar: &Bar, front: bool) -> String {
    let (sign, name, value) = if front {
        ("+", "a_F", bar.arm_front)
    } else {
        ("-", "a_R", bar.arm_rear)
    };
    if bar.literal_arms {
        format!("z_b {sign} {value:?}*theta")
    } else {
        format!("z_b {sign} {name}*theta")
    }
}

// ------------------------------------------------------------------------------------------
// Strategies
// ------------------------------------------------------------------------------------------

/// Log-uniform in `[low, high]`, rounded to 4 significant digits (readable failing cases).
fn log_uniform(low: f64, high: f64) -> impl Strategy<Value = f64> {
    (low.ln()..=high.ln()).prop_map(|x| {
        let rounded: f64 = format!("{:.3e}", x.exp()).parse().unwrap_or(1.0);
        rounded.max(f64::MIN_POSITIVE)
    })
}

/// A lever arm in `[0.1, 2]` m, with 3 decimals.
fn arm() -> impl Strategy<Value = f64> {
    (100u32..=2000).prop_map(|mm| f64::from(mm) / 1000.0)
}

/// The far end of an element from node `from` among `nodes` nodes and `roads` roads.
fn end_from(from: usize, kind: u8, other: usize, road: usize, nodes: usize) -> End {
    match kind {
        0 if nodes > 1 => End::Node(if other >= from { other + 1 } else { other }),
        0 | 1 => End::Ground,
        _ => End::Road(road),
    }
}

fn link(nodes: usize, roads: usize, low: f64, high: f64) -> impl Strategy<Value = Link> {
    (
        log_uniform(low, high),
        0..nodes,
        0u8..3,
        0..nodes.max(2) - 1,
        0..roads,
        any::<bool>(),
    )
        .prop_map(move |(value, from, kind, other, road, flip)| Link {
            value,
            from,
            to: end_from(from, kind, other, road, nodes),
            flip,
        })
}

fn bar() -> impl Strategy<Value = Bar> {
    (
        log_uniform(10.0, 1000.0),
        log_uniform(1.0, 1000.0),
        arm(),
        arm(),
        any::<bool>(),
        any::<bool>(),
        proptest::option::of(log_uniform(1.0, 100.0)),
        proptest::option::of(log_uniform(1.0, 100.0)),
    )
        .prop_map(
            |(mass, inertia, arm_front, arm_rear, literal_arms, points_as_definitions, f, r)| Bar {
                mass,
                inertia,
                arm_front,
                arm_rear,
                literal_arms,
                points_as_definitions,
                end_masses: [f, r],
            },
        )
}

/// A random system. With `grounded`, every node also gets a spring and a damper to the ground
/// or a road, so K and C are positive definite.
fn system(grounded: bool) -> impl Strategy<Value = System> {
    (1..=6usize, any::<bool>(), 1..=2usize).prop_flat_map(move |(points, with_bar, roads)| {
        let nodes = points + if with_bar { 2 } else { 0 };
        let bodies = points + usize::from(with_bar);
        let bar = if with_bar {
            bar().prop_map(Some).boxed()
        } else {
            Just(None).boxed()
        };
        (
            vec(log_uniform(1.0, 1000.0), points),
            bar,
            vec(link(nodes, roads, 1e2, 1e6), 0..=2 * nodes),
            vec(link(nodes, roads, 1e0, 1e4), 0..=2 * nodes),
            vec(
                (0..nodes, 0u8..3, 0..nodes.max(2) - 1, 0..roads)
                    .prop_map(move |(f, k, o, r)| (f, end_from(f, k, o, r, nodes))),
                0..=3,
            ),
            proptest::sample::subsequence((0..bodies).collect::<Vec<_>>(), 0..=bodies),
            prop_oneof![Just(9.81), log_uniform(1.0, 30.0)],
            any::<bool>(),
            vec(
                (
                    log_uniform(1e2, 1e6),
                    log_uniform(1e0, 1e4),
                    0..=roads,
                    any::<bool>(),
                ),
                nodes,
            ),
        )
            .prop_map(
                move |(masses, bar, springs, dampers, actuators, gravity, g, heights_up, holds)| {
                    let mut system = System {
                        masses,
                        bar,
                        roads,
                        springs,
                        dampers,
                        actuators,
                        gravity,
                        g,
                        heights_up,
                    };
                    if grounded {
                        for (node, (k, c, road, flip)) in holds.into_iter().enumerate() {
                            // road == roads: the ground; otherwise that road.
                            let to = if road == roads {
                                End::Ground
                            } else {
                                End::Road(road)
                            };
                            let hold = |value| Link {
                                value,
                                from: node,
                                to,
                                flip,
                            };
                            system.springs.push(hold(k));
                            system.dampers.push(hold(c));
                        }
                    }
                    system
                },
            )
    })
}

/// A random system with gravity only where springs carry it: a static equilibrium exists.
fn system_in_equilibrium(grounded: bool) -> impl Strategy<Value = System> {
    system(grounded).prop_map(System::with_supported_gravity)
}

// ------------------------------------------------------------------------------------------
// Helpers
// ------------------------------------------------------------------------------------------

/// Derives a system that must derive.
fn derive_ok(system: &System) -> Result<(Derivation, String), TestCaseError> {
    let text = system.spec();
    match try_derive_text(&text) {
        Ok(d) => Ok((d, text)),
        Err(e) => Err(TestCaseError::fail(format!("{e}\n--- spec ---\n{text}"))),
    }
}

/// `|a − b| ≤ rel · max(|a|, |b|)` entrywise, the maximum taken over the whole matrices.
fn assert_matrix_close(
    actual: &DMatrix<f64>,
    expected: &DMatrix<f64>,
    rel: f64,
    what: &str,
) -> Result<(), TestCaseError> {
    prop_assert_eq!(actual.shape(), expected.shape(), "{}: shape", what);
    let scale = actual.amax().max(expected.amax());
    for i in 0..actual.nrows() {
        for j in 0..actual.ncols() {
            let (a, e) = (actual[(i, j)], expected[(i, j)]);
            prop_assert!(
                (a - e).abs() <= rel * scale,
                "{}[{},{}]: {} != {} (scale {})\nactual {}expected {}",
                what,
                i,
                j,
                a,
                e,
                scale,
                actual,
                expected
            );
        }
    }
    Ok(())
}

/// The closure `Model::evaluate` takes: coordinates at `q`, their rates at `v`, every input 0.
fn state<'a>(coordinates: &'a [Symbol], q: &'a [f64], v: &'a [f64]) -> impl Fn(Atom) -> f64 + 'a {
    move |a: Atom| match coordinates.iter().position(|c| *c == a.symbol) {
        Some(i) if a.order == 0 => q[i],
        Some(i) if a.order == 1 => v[i],
        _ => 0.0,
    }
}

fn quadratic_form(m: &DMatrix<f64>, x: &DVector<f64>) -> f64 {
    0.5 * x.dot(&(m * x))
}

/// `½ |x|ᵀ |M| |x|`: the size of the terms of a quadratic form, for rounding tolerances.
fn quadratic_scale(m: &DMatrix<f64>, x: &DVector<f64>) -> f64 {
    quadratic_form(&m.abs(), &x.abs())
}

/// Cases per property; `PROPTEST_CASES=n` runs more (or fewer).
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

// ------------------------------------------------------------------------------------------
// Properties 0–4, 6 on random lumped systems
// ------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        // Minimal failing cases are kept as plain #[test]s below, not in regression files.
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Property 0: the linear model is the assembly of the elements. M = Σ m·v·vᵀ over the
    /// masses (v: the position's coefficients), K = Σ k·b·bᵀ and G = −Σ k·b·b_dᵀ over the
    /// springs (b, b_d: the extension's coefficients on q and on the roads), C and G_rate the
    /// same over the dampers, F = [∂along/∂q] over the actuators; all computed here from the
    /// test's own description of the system.
    #[test]
    fn matrices_are_the_assembled_elements(system in system_in_equilibrium(false)) {
        let (d, _) = derive_ok(&system)?;
        let l = &d.linear;
        let (k, g) = system.assemble(&system.springs);
        let (c, g_rate) = system.assemble(&system.dampers);
        let rel = 1e-12;
        assert_matrix_close(&l.m, &system.mass_matrix(), rel, "M")?;
        assert_matrix_close(&l.k, &k, rel, "K")?;
        assert_matrix_close(&l.c, &c, rel, "C")?;
        assert_matrix_close(&l.f, &system.control_matrix(), rel, "F")?;
        assert_matrix_close(&l.g, &g, rel, "G")?;
        assert_matrix_close(&l.g_rate, &g_rate, rel, "G_rate")?;
    }

    /// Property 1: M is symmetric positive definite (every coordinate carries mass or inertia);
    /// K and C are symmetric positive semidefinite (sums of k·b·bᵀ with k ≥ 0). Symmetry is
    /// exact, symbolically: the mixed partials ∂²V/∂qᵢ∂qⱼ and ∂²V/∂qⱼ∂qᵢ have one canonical
    /// form. Definiteness: eigenvalues > 0 for M, ≥ −1e-12·n·max|entry| for K and C.
    #[test]
    fn mass_is_positive_definite_stiffness_and_damping_semidefinite(
        system in system_in_equilibrium(false)
    ) {
        let (d, text) = derive_ok(&system)?;
        let l = &d.linear;
        let n = system.coordinates();
        for (name, sym, num) in [("M", &l.m_sym, &l.m), ("C", &l.c_sym, &l.c), ("K", &l.k_sym, &l.k)] {
            for i in 0..n {
                for j in 0..n {
                    prop_assert_eq!(&sym[i][j], &sym[j][i], "{} symbolic [{},{}]\n{}", name, i, j, text);
                    prop_assert_eq!(num[(i, j)], num[(j, i)], "{} numeric [{},{}]", name, i, j);
                }
            }
            // λ_min > −δ exactly when the Cholesky factorization of num + δ·I exists. (Cholesky,
            // not nalgebra's SymmetricEigen, decides: the eigensolver returns NaN for some
            // matrices with many zeros. Its eigenvalues only go into the message.)
            let shift = if name == "M" { 0.0 } else { 1e-12 * num.amax() * n as f64 };
            let shifted = num + DMatrix::identity(n, n) * shift;
            let eigenvalues = SymmetricEigen::new(num.clone()).eigenvalues;
            prop_assert!(
                (num.amax() == 0.0 && name != "M") || Cholesky::new(shifted).is_some(),
                "{} has an eigenvalue below −{:e}: {}{}", name, shift, eigenvalues, num
            );
        }
    }

    /// Property 2: the energies are the quadratic forms of the matrices. At random rates v,
    /// T = ½ vᵀ M v and D = ½ vᵀ C v (inputs zero); at random displacements δ from the static
    /// equilibrium q₀, V(q₀ + δ) − V(q₀) = ½ δᵀ K δ exactly (V is quadratic and stationary at
    /// q₀), up to rounding of V's terms. T, V and D are evaluated by the model itself.
    #[test]
    fn energies_are_the_quadratic_forms_of_the_matrices(
        system in system_in_equilibrium(false),
        rates in vec(-1.0..1.0f64, 8),
        offsets in vec(-1.0..1.0f64, 8),
    ) {
        let (d, text) = derive_ok(&system)?;
        let model = &d.model;
        let n = system.coordinates();
        let coordinates: Vec<Symbol> = model.coordinates.iter().map(|c| c.symbol).collect();
        let v = DVector::from_row_slice(&rates[..n]);
        let delta = DVector::from_row_slice(&offsets[..n]);
        let q0 = DVector::from_row_slice(&d.linear.equilibrium);
        let q1 = &q0 + &delta;
        let zero = vec![0.0; n];

        let t = model.evaluate(&model.kinetic_energy(), &state(&coordinates, &zero, v.as_slice()));
        let t_expected = quadratic_form(&d.linear.m, &v);
        prop_assert!(
            (t - t_expected).abs() <= 1e-12 * quadratic_scale(&d.linear.m, &v),
            "T = {} != {}\n{}", t, t_expected, text
        );
        // T does not depend on the positions here (linear kinematics).
        let t_moved = model.evaluate(&model.kinetic_energy(), &state(&coordinates, q1.as_slice(), v.as_slice()));
        prop_assert_eq!(t, t_moved);

        let dissipation = model.evaluate(
            &model.dissipation_function(),
            &state(&coordinates, q1.as_slice(), v.as_slice()),
        );
        let d_expected = quadratic_form(&d.linear.c, &v);
        prop_assert!(
            (dissipation - d_expected).abs() <= 1e-12 * quadratic_scale(&d.linear.c, &v),
            "D = {} != {}\n{}", dissipation, d_expected, text
        );

        let at0 = state(&coordinates, q0.as_slice(), &zero);
        let at1 = state(&coordinates, q1.as_slice(), &zero);
        let v0 = model.evaluate(&model.potential_energy(), &at0);
        let v1 = model.evaluate(&model.potential_energy(), &at1);
        // Rounding scale: the magnitudes of V's terms at both points.
        let term_scale: f64 = model
            .potential
            .iter()
            .map(|term| model.evaluate(&term.expr, &at0).abs() + model.evaluate(&term.expr, &at1).abs())
            .sum();
        let expected = quadratic_form(&d.linear.k, &delta);
        prop_assert!(
            (v1 - v0 - expected).abs() <= 1e-12 * (term_scale + quadratic_scale(&d.linear.k, &delta)),
            "V(q0 + δ) − V(q0) = {} != ½ δᵀKδ = {} (terms {})\n{}", v1 - v0, expected, term_scale, text
        );
    }

    /// Property 3: the static equilibrium balances gravity, K q₀ = −∂(Σ m·g·h)/∂q, with the
    /// load computed here from the bodies the spec puts gravity on. When the weight of some body
    /// is carried by no chain of springs to the ground (see `System::supported`), there is no
    /// equilibrium and the derivation says so with `ModelError::NoEquilibrium`.
    #[test]
    fn the_static_equilibrium_balances_gravity(system in system(false)) {
        let text = system.spec();
        let result = try_derive_text(&text);
        if !system.has_equilibrium() {
            match result {
                Err(ModelError::NoEquilibrium { message, .. }) => {
                    prop_assert!(message.contains("no static equilibrium"), "{}", message);
                }
                Err(e) => prop_assert!(false, "expected NoEquilibrium, got {}\n{}", e, text),
                Ok(d) => prop_assert!(
                    false,
                    "expected NoEquilibrium, got q0 = {:?}\n{}", d.linear.equilibrium, text
                ),
            }
            return Ok(());
        }
        let d = result.map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        let q0 = DVector::from_row_slice(&d.linear.equilibrium);
        let load = system.gravity_load();
        let k = &d.linear.k;
        let balance = k * &q0;
        // A (normwise) backward-stable solve leaves a residual of some ε·‖K‖·‖q₀‖ in any row,
        // even in a row with small entries, so the bound is normwise. Over 5·10⁴ cases the
        // residual stays below 1e-13 of the scale (above 1e-14 in about 1 case in 600); the
        // bound is 1e-12 ≈ 4500 ε.
        let norm_k = k.row_iter().map(|row| row.abs().sum()).fold(0.0, f64::max);
        let scale = norm_k * q0.amax() + load.amax();
        for i in 0..q0.len() {
            prop_assert!(
                (balance[i] - load[i]).abs() <= 1e-12 * scale,
                "(K q0)[{}] = {} != load {} (scale {})\n{}", i, balance[i], load[i], scale, text
            );
        }
    }

    /// Property 4a: the state-space form is [[0, I], [−M⁻¹K, −M⁻¹C]], B = [0; M⁻¹F] and
    /// E = [0; M⁻¹[G G_rate]] (the rate columns only when some damper sees a road), computed
    /// here with a Cholesky solve from the derived M, C, K, F, G, G_rate.
    #[test]
    fn state_space_is_the_first_order_form(system in system_in_equilibrium(false)) {
        let (d, _) = derive_ok(&system)?;
        let (l, s) = (&d.linear, &d.state_space);
        let n = system.coordinates();
        let solve = |rhs: &DMatrix<f64>| Cholesky::new(l.m.clone()).expect("M > 0").solve(rhs);
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&-solve(&l.k));
        a.view_mut((n, n), (n, n)).copy_from(&-solve(&l.c));
        // The upper blocks exactly.
        prop_assert_eq!(s.a.view((0, 0), (n, 2 * n)).into_owned(), a.view((0, 0), (n, 2 * n)).into_owned());
        assert_matrix_close(&s.a, &a, 1e-9, "A")?;
        let stack = |lower: DMatrix<f64>| {
            let mut out = DMatrix::zeros(2 * n, lower.ncols());
            out.view_mut((n, 0), (n, lower.ncols())).copy_from(&lower);
            out
        };
        assert_matrix_close(&s.b, &stack(solve(&l.f)), 1e-9, "B")?;
        let uses_rates = l.g_rate.iter().any(|v| *v != 0.0);
        prop_assert_eq!(s.includes_rates, uses_rates);
        let w = if uses_rates {
            let mut w = DMatrix::zeros(n, 2 * system.roads);
            w.columns_mut(0, system.roads).copy_from(&l.g);
            w.columns_mut(system.roads, system.roads).copy_from(&l.g_rate);
            w
        } else {
            l.g.clone()
        };
        assert_matrix_close(&s.e, &stack(solve(&w)), 1e-9, "E")?;
    }

    /// Property 4b: a passive system whose every point mass and bar point is held by a spring
    /// and a damper to the ground (K > 0, C > 0) is asymptotically stable: every eigenvalue of
    /// A has a negative real part. (vᴴ(Mλ² + Cλ + K)v = 0 with M, C, K > 0 gives Re λ < 0.)
    #[test]
    fn grounded_passive_systems_are_stable(system in system_in_equilibrium(true)) {
        let (d, text) = derive_ok(&system)?;
        for lambda in d.state_space.a.complex_eigenvalues().iter() {
            prop_assert!(lambda.re < 0.0, "eigenvalue {} of A\n{}", lambda, text);
        }
    }

    /// Property 6: the derivation is deterministic. Two derivations of the same text (each with
    /// its own symbol table and hash maps) give `==` symbolic equations and matrices and
    /// bit-identical numbers, or the same error.
    #[test]
    fn deriving_twice_gives_identical_results(system in system(false)) {
        let text = system.spec();
        match (try_derive_text(&text), try_derive_text(&text)) {
            (Ok(x), Ok(y)) => {
                for (a, b) in x.equations.equations.iter().zip(&y.equations.equations) {
                    prop_assert_eq!(&a.lhs, &b.lhs);
                    prop_assert_eq!(&a.rhs, &b.rhs);
                }
                let symbolic = |l: &ridegen::mechanics::LinearModel| -> Vec<SymbolicMatrix> {
                    vec![
                        l.m_sym.clone(), l.c_sym.clone(), l.k_sym.clone(),
                        l.f_sym.clone(), l.g_sym.clone(), l.g_rate_sym.clone(),
                    ]
                };
                prop_assert_eq!(symbolic(&x.linear), symbolic(&y.linear));
                let bits = |m: &DMatrix<f64>| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                let numeric = |d: &Derivation| {
                    let (l, s) = (&d.linear, &d.state_space);
                    [&l.m, &l.c, &l.k, &l.f, &l.g, &l.g_rate, &s.a, &s.b, &s.e]
                        .map(|m| (m.shape(), bits(m)))
                };
                prop_assert_eq!(numeric(&x), numeric(&y));
                let equilibrium = |d: &Derivation| {
                    d.linear.equilibrium.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                };
                prop_assert_eq!(equilibrium(&x), equilibrium(&y));
            }
            (Err(a), Err(b)) => prop_assert_eq!(a.to_string(), b.to_string()),
            (a, b) => prop_assert!(
                false,
                "one derivation failed: {:?} / {:?}",
                a.err().map(|e| e.to_string()),
                b.err().map(|e| e.to_string())
            ),
        }
    }
}

// ------------------------------------------------------------------------------------------
// Property 5: a left/right-symmetric full car does not roll under a symmetric road input
// ------------------------------------------------------------------------------------------

/// A full car (body heave `z_s`, roll `phi`, pitch `theta`, four wheels, optionally a seat),
/// symmetric about its centre line: per axle (index 0 rear, 1 front) one value of each wheel
/// parameter and of the lateral distance, though the spec declares every corner's parameters
/// separately (`k_s_RL`, `k_s_RR`, ...) with equal values. The seat is on the centre line.
#[derive(Clone, Debug)]
struct FullCar {
    body_mass: f64,
    roll_inertia: f64,
    pitch_inertia: f64,
    wheel_mass: [f64; 2],
    suspension_stiffness: [f64; 2],
    suspension_damping: [f64; 2],
    tyre_stiffness: [f64; 2],
    /// Zero or positive: with tyre damping the road rates are inputs too.
    tyre_damping: [f64; 2],
    half_track: [f64; 2],
    /// Distances of the axles from the centre of mass (rear behind, front ahead).
    axle_distance: [f64; 2],
    seat: Option<Seat>,
    gravity: bool,
    /// Order of the coordinates in the spec (a permutation of `FullCar::COORDINATES`).
    coordinate_order: Vec<usize>,
    /// Order of the road inputs in the spec.
    road_order: Vec<usize>,
}

/// A seat on the centre line, at a signed longitudinal distance from the centre of mass.
#[derive(Clone, Debug)]
struct Seat {
    mass: f64,
    stiffness: f64,
    damping: f64,
    longitudinal: f64,
    /// Write the seat's roll lever arm as a parameter `s1 = 0` (instead of leaving it out).
    explicit_zero_lateral: bool,
}

/// Corners: name, axle (0 rear, 1 front), side (+1 left, −1 right).
const CORNERS: [(&str, usize, f64); 4] = [
    ("RL", 0, 1.0),
    ("RR", 0, -1.0),
    ("FL", 1, 1.0),
    ("FR", 1, -1.0),
];

impl FullCar {
    const COORDINATES: [&'static str; 8] = [
        "z_s", "phi", "theta", "z_u_RL", "z_u_RR", "z_u_FL", "z_u_FR", "z_seat",
    ];

    fn spec(&self) -> String {
        let mut t = String::from("[model]\nname = \"symmetric_full_car\"\n\n[parameters]\n");
        let mut parameter = |name: &str, value: f64| {
            let _ = writeln!(t, "{name} = {{ value = {value:?} }}");
        };
        parameter("m_s", self.body_mass);
        parameter("I_x", self.roll_inertia);
        parameter("I_y", self.pitch_inertia);
        for (corner, axle, _) in CORNERS {
            parameter(&format!("m_u_{corner}"), self.wheel_mass[axle]);
            parameter(&format!("k_s_{corner}"), self.suspension_stiffness[axle]);
            parameter(&format!("c_s_{corner}"), self.suspension_damping[axle]);
            parameter(&format!("k_t_{corner}"), self.tyre_stiffness[axle]);
            parameter(&format!("c_t_{corner}"), self.tyre_damping[axle]);
            parameter(&format!("w_{corner}"), self.half_track[axle]);
            parameter(&format!("L_{corner}"), self.axle_distance[axle]);
        }
        if let Some(seat) = &self.seat {
            parameter("m_seat", seat.mass);
            parameter("k_seat", seat.stiffness);
            parameter("c_seat", seat.damping);
            parameter("s2", seat.longitudinal);
            if seat.explicit_zero_lateral {
                parameter("s1", 0.0);
            }
        }
        parameter("g", 9.81);
        for &i in &self.coordinate_order {
            let _ = writeln!(t, "\n[[coordinates]]\nname = \"{}\"", Self::COORDINATES[i]);
        }
        for (corner, _, _) in CORNERS {
            let _ = writeln!(t, "\n[[controls]]\nname = \"f_{corner}\"");
        }
        for &r in &self.road_order {
            let _ = writeln!(t, "\n[[disturbances]]\nname = \"zr_{}\"", CORNERS[r].0);
        }
        let _ = writeln!(t, "\n[definitions]");
        for (corner, axle, side) in CORNERS {
            let roll = if side > 0.0 { "+" } else { "-" };
            let pitch = if axle == 1 { "+" } else { "-" };
            let _ = writeln!(
                t,
                "defl_{corner} = \"z_s {roll} w_{corner}*phi {pitch} L_{corner}*theta - z_u_{corner}\""
            );
            let _ = writeln!(t, "tyre_{corner} = \"z_u_{corner} - zr_{corner}\"");
        }
        if let Some(seat) = &self.seat {
            let roll = if seat.explicit_zero_lateral {
                " + s1*phi"
            } else {
                ""
            };
            let _ = writeln!(t, "defl_seat = \"z_seat - z_s - s2*theta{roll}\"");
        }
        let mut element = |table: &str, pairs: &[(&str, String)]| {
            let _ = writeln!(t, "\n[[{table}]]");
            for (key, value) in pairs {
                let _ = writeln!(t, "{key} = \"{value}\"");
            }
        };
        let mut bodies = vec![("m_s".to_string(), "z_s".to_string())];
        for (corner, _, _) in CORNERS {
            bodies.push((format!("m_u_{corner}"), format!("z_u_{corner}")));
        }
        if self.seat.is_some() {
            bodies.push(("m_seat".into(), "z_seat".into()));
        }
        for (mass, position) in &bodies {
            element(
                "masses",
                &[("mass", mass.clone()), ("position", position.clone())],
            );
        }
        element(
            "inertias",
            &[("inertia", "I_x".into()), ("angle", "phi".into())],
        );
        element(
            "inertias",
            &[("inertia", "I_y".into()), ("angle", "theta".into())],
        );
        let mut links: Vec<(String, String, String)> = Vec::new();
        for (corner, _, _) in CORNERS {
            for kind in ["s", "t"] {
                let extension = if kind == "s" { "defl" } else { "tyre" };
                links.push((
                    format!("k_{kind}_{corner}"),
                    format!("c_{kind}_{corner}"),
                    format!("{extension}_{corner}"),
                ));
            }
        }
        if self.seat.is_some() {
            links.push(("k_seat".into(), "c_seat".into(), "defl_seat".into()));
        }
        for (k, c, extension) in &links {
            element(
                "springs",
                &[("stiffness", k.clone()), ("extension", extension.clone())],
            );
            element(
                "dampers",
                &[("damping", c.clone()), ("extension", extension.clone())],
            );
        }
        for (corner, _, _) in CORNERS {
            element(
                "actuators",
                &[
                    ("force", format!("f_{corner}")),
                    ("along", format!("defl_{corner}")),
                ],
            );
        }
        if self.gravity {
            for (mass, height) in &bodies {
                element(
                    "gravity",
                    &[("mass", mass.clone()), ("height", height.clone())],
                );
            }
        }
        t
    }
}

fn full_car() -> impl Strategy<Value = FullCar> {
    any::<bool>().prop_flat_map(|with_seat| {
        let coordinates = if with_seat { 8 } else { 7 };
        let pair = |low: f64, high: f64| [log_uniform(low, high), log_uniform(low, high)];
        let tyre_damping = prop_oneof![Just(0.0), log_uniform(10.0, 1000.0)];
        let seat = (
            log_uniform(50.0, 150.0),
            log_uniform(5e3, 5e4),
            log_uniform(100.0, 2000.0),
            (-1000i32..=1000).prop_map(|mm| f64::from(mm) / 1000.0),
            any::<bool>(),
        )
            .prop_map(
                |(mass, stiffness, damping, longitudinal, explicit_zero_lateral)| Seat {
                    mass,
                    stiffness,
                    damping,
                    longitudinal,
                    explicit_zero_lateral,
                },
            );
        (
            (
                log_uniform(200.0, 2000.0),
                log_uniform(100.0, 1000.0),
                log_uniform(500.0, 5000.0),
            ),
            (
                pair(20.0, 100.0),
                pair(1e4, 1e5),
                pair(300.0, 5000.0),
                pair(1e5, 1e6),
                [tyre_damping.clone(), tyre_damping],
            ),
            ([arm(), arm()], [arm(), arm()]),
            if with_seat {
                seat.prop_map(Some).boxed()
            } else {
                Just(None).boxed()
            },
            any::<bool>(),
            Just((0..coordinates).collect::<Vec<_>>()).prop_shuffle(),
            Just((0..4).collect::<Vec<_>>()).prop_shuffle(),
        )
            .prop_map(
                |(
                    (body_mass, roll_inertia, pitch_inertia),
                    (
                        wheel_mass,
                        suspension_stiffness,
                        suspension_damping,
                        tyre_stiffness,
                        tyre_damping,
                    ),
                    (half_track, axle_distance),
                    seat,
                    gravity,
                    coordinate_order,
                    road_order,
                )| FullCar {
                    body_mass,
                    roll_inertia,
                    pitch_inertia,
                    wheel_mass,
                    suspension_stiffness,
                    suspension_damping,
                    tyre_stiffness,
                    tyre_damping,
                    half_track: half_track.map(|w| w.min(1.2)),
                    axle_distance,
                    seat,
                    gravity,
                    coordinate_order,
                    road_order,
                },
            )
    })
}

/// The largest roll (φ, φ̇) component of the Krylov vectors Aᵏ·E·w, k = 0..2n, each relative
/// to the size its computation rounds at, ‖A‖·‖A^(k−1)·E·w‖ (‖E‖·‖w‖ for k = 0); and the same
/// for the left/right differences of the wheels' states.
fn roll_in_krylov_space(
    a: &DMatrix<f64>,
    e: &DMatrix<f64>,
    w: &DVector<f64>,
    roll: usize,
    wheel_pairs: &[(usize, usize)],
) -> (f64, f64) {
    let n = a.nrows() / 2;
    let (mut roll_part, mut asymmetry) = (0.0f64, 0.0f64);
    let mut v = e * w;
    let mut scale = e.amax() * w.amax() * e.ncols() as f64;
    for _ in 0..=2 * n {
        if scale == 0.0 {
            break;
        }
        roll_part = roll_part.max(v[roll].abs().max(v[n + roll].abs()) / scale);
        for &(left, right) in wheel_pairs {
            for offset in [0, n] {
                asymmetry = asymmetry.max((v[offset + left] - v[offset + right]).abs() / scale);
            }
        }
        let size = v.amax();
        if size == 0.0 {
            break;
        }
        v /= size;
        scale = a.amax() * 2.0 * n as f64;
        v = a * v;
    }
    (roll_part, asymmetry)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Property 5: mirror symmetry. The car's equations commute with the reflection
    /// left ↔ right (φ → −φ, z_u_RL ↔ z_u_RR, z_u_FL ↔ z_u_FR), so A and E map inputs that are
    /// symmetric (d = (a, a, b, b) on RL, RR, FL, FR, and so the rates) into the symmetric
    /// subspace: every Krylov vector Aᵏ·E·d, k = 0..2n, has zero roll and equal left and right
    /// wheels, to rounding relative to the matrices' scale. The static equilibrium does not
    /// roll either. Conversely an antisymmetric input (a, −a, b, −b) does excite roll (the
    /// check would pass vacuously if roll never responded to anything).
    #[test]
    fn a_symmetric_car_does_not_roll_under_a_symmetric_road(
        car in full_car(),
        a in prop_oneof![-1.0..-0.1f64, 0.1..1.0f64],
        b in -1.0..1.0f64,
        rates in (-1.0..1.0f64, -1.0..1.0f64),
    ) {
        let text = car.spec();
        let d = try_derive_text(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        let index = |name: &str| {
            d.model.coordinates.iter().position(|c| c.name == name).expect("coordinate")
        };
        let roll = index("phi");
        let wheels = [
            (index("z_u_RL"), index("z_u_RR")),
            (index("z_u_FL"), index("z_u_FR")),
        ];
        let q0 = &d.linear.equilibrium;
        let q_scale = q0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        prop_assert!(q0[roll].abs() <= 1e-12 * q_scale, "q0 = {:?}\n{}", q0, text);

        let s = &d.state_space;
        let input = |sign: f64| {
            DVector::from_iterator(s.disturbance_names.len(), s.disturbance_names.iter().map(|name| {
                // zr_RL, zr_RL_dot, ...: the corner is the two letters after `zr_`.
                let corner = &name[3..5];
                let value = match (corner, name.ends_with("_dot")) {
                    ("RL" | "RR", false) => a,
                    ("RL" | "RR", true) => rates.0,
                    (_, false) => b,
                    (_, true) => rates.1,
                };
                // The right wheels get the mirrored sign.
                if corner.ends_with('R') { sign * value } else { value }
            }))
        };
        let (symmetric_roll, asymmetry) =
            roll_in_krylov_space(&s.a, &s.e, &input(1.0), roll, &wheels);
        // Over thousands of cases the symmetric input leaves at most ~1e-12 (rounding, grown
        // over 2n products with A) and the antisymmetric one at least ~1e-6 (the weakest roll
        // coupling: narrow track, large roll inertia); the bounds sit in the gap between.
        prop_assert!(symmetric_roll <= 1e-10, "roll under a symmetric input: {:e}\n{}", symmetric_roll, text);
        prop_assert!(asymmetry <= 1e-10, "left/right asymmetry: {:e}\n{}", asymmetry, text);
        let (antisymmetric_roll, _) =
            roll_in_krylov_space(&s.a, &s.e, &input(-1.0), roll, &wheels);
        prop_assert!(
            antisymmetric_roll >= 1e-8,
            "no roll under an antisymmetric input: {:e}\n{}", antisymmetric_roll, text
        );
    }
}

// ------------------------------------------------------------------------------------------
// Minimal cases the properties found
// ------------------------------------------------------------------------------------------

/// Found by property 2 (V − V(q₀) was not ½ δᵀKδ: V was not stationary at q₀) and reduced by
/// hand: a mass hanging on its own spring, next to an unloaded grounded pair. Its sag is
/// m·g/k₂ = 0.01 m, and every other coordinate stays at 0; the equilibrium came out as
/// x2 = −0.009999999989, a residual force of 1.1e-8 N. nalgebra 0.35's `svd(true, true)`
/// decomposes this K wrongly (singular values 40020.7 and 1000.5 for 40000 and 1000,
/// dimforge/nalgebra#1172), and Newton's method, refining with the wrong decomposition,
/// stopped at its tolerance.
#[test]
fn a_sag_next_to_a_coupled_pair_is_exact() {
    let text = r#"
[model]
name = "sag"
[parameters]
m = { value = 1.0 }
k_1 = { value = 40000.0 }
k_2 = { value = 1000.0 }
k_3 = { value = 40000.0 }
k_4 = { value = 500000.0 }
g = { value = 10.0 }
[[coordinates]]
name = "x1"
[[coordinates]]
name = "x2"
[[coordinates]]
name = "x3"
[[coordinates]]
name = "x4"
[[masses]]
mass = "m"
position = "x1"
[[masses]]
mass = "m"
position = "x2"
[[masses]]
mass = "m"
position = "x3"
[[masses]]
mass = "m"
position = "x4"
[[springs]]
stiffness = "k_1"
extension = "x1"
[[springs]]
stiffness = "k_2"
extension = "x2"
[[springs]]
stiffness = "k_3"
extension = "x3"
[[springs]]
stiffness = "k_4"
extension = "x1 - x4"
[[gravity]]
mass = "m"
height = "x2"
"#;
    let d = try_derive_text(text).unwrap_or_else(|e| panic!("{e}"));
    let q0 = &d.linear.equilibrium;
    assert!((q0[1] + 0.01).abs() <= 1e-15, "x2 = {}", q0[1]);
    for i in [0, 2, 3] {
        assert!(q0[i].abs() <= 1e-15, "x{} = {}", i + 1, q0[i]);
    }
    // V is stationary at q0: moving x2 by δ changes V by ½·k₂·δ² only.
    let model = &d.model;
    let coordinates: Vec<Symbol> = model.coordinates.iter().map(|c| c.symbol).collect();
    let zero = [0.0; 4];
    let moved = [q0[0], q0[1] + 0.5, q0[2], q0[3]];
    let v0 = model.evaluate(&model.potential_energy(), &state(&coordinates, q0, &zero));
    let v1 = model.evaluate(
        &model.potential_energy(),
        &state(&coordinates, &moved, &zero),
    );
    let expected = 0.5 * 1000.0 * 0.25;
    assert!(
        (v1 - v0 - expected).abs() <= 1e-12 * expected,
        "{} != {expected}",
        v1 - v0
    );
}

/// A degenerate input for the equilibrium's least-squares step, met while fixing the case
/// above: three masses on their own springs and five free ones, so K = diag(16950, 5099, 100,
/// 0, 0, 0, 0, 0) is singular. (nalgebra's `SymmetricEigen` of [[0, K], [Kᵀ, 0]], one way to
/// get the SVD of K, gives NaN here, and the derivation then reported no equilibrium.) The
/// loaded mass sags by m·g/k₃; the free ones, unloaded, stay at 0.
#[test]
fn free_unloaded_coordinates_beside_a_sag_stay_at_rest() {
    let mut text = String::from("[model]\nname = \"free\"\n[parameters]\nm = { value = 1.0 }\n");
    text += "k_1 = { value = 16950.0 }\nk_2 = { value = 5099.0 }\nk_3 = { value = 100.0 }\n";
    text += "g = { value = 9.81 }\n";
    for i in 1..=8 {
        let _ = writeln!(text, "[[coordinates]]\nname = \"x{i}\"");
    }
    for i in 1..=8 {
        let _ = writeln!(text, "[[masses]]\nmass = \"m\"\nposition = \"x{i}\"");
    }
    for i in 1..=3 {
        let _ = writeln!(
            text,
            "[[springs]]\nstiffness = \"k_{i}\"\nextension = \"x{i}\""
        );
    }
    text += "[[gravity]]\nmass = \"m\"\nheight = \"x3\"\n";
    let d = try_derive_text(&text).unwrap_or_else(|e| panic!("{e}"));
    let q0 = &d.linear.equilibrium;
    assert!((q0[2] + 0.0981).abs() <= 1e-16, "x3 = {}", q0[2]);
    for (i, q) in q0.iter().enumerate().filter(|(i, _)| *i != 2) {
        assert_eq!(*q, 0.0, "x{}", i + 1);
    }
}

/// Found by property 3 in CI: a bar held by one spring at its front point only, loaded by its
/// weight. Its stiffness k·[1, a; a, a²] is singular, the weight is not in its range, and there
/// is no equilibrium. But a = 0.1 is not exact in binary: k·a·a − (k·a)²/k rounds to 2e-16,
/// not 0, so LU found a "solution" z_b = 3.5e16, θ = −3.5e17 that balances the rounding. The
/// step is now a least-squares one when an LU pivot is at the rounding level.
#[test]
fn a_bar_on_one_spring_with_an_inexact_arm_has_no_equilibrium() {
    let text = r#"
[model]
name = "one_spring_bar"
[parameters]
m_1 = { value = 1.0, positive = true }
m_b = { value = 47.56, positive = true }
I_b = { value = 1.0, positive = true }
a_F = { value = 0.1, unit = "m" }
k_1 = { value = 100.0, unit = "N/m" }
k_2 = { value = 100.0, unit = "N/m" }
g = { value = 9.81 }
[[coordinates]]
name = "x1"
[[coordinates]]
name = "z_b"
[[coordinates]]
name = "theta"
unit = "rad"
[[masses]]
mass = "m_1"
position = "x1"
[[masses]]
mass = "m_b"
position = "z_b"
[[inertias]]
inertia = "I_b"
angle = "theta"
[[springs]]
stiffness = "k_1"
extension = "z_b + a_F*theta"
[[springs]]
stiffness = "k_2"
extension = "x1"
[[gravity]]
mass = "m_b"
height = "-z_b"
"#;
    match try_derive_text(text) {
        Err(ModelError::NoEquilibrium { message, .. }) => {
            assert!(message.contains("no static equilibrium"), "{message}");
            assert!(message.contains("`z_b`"), "{message}");
        }
        Err(e) => panic!("expected NoEquilibrium, got {e}"),
        Ok(d) => panic!(
            "expected NoEquilibrium, got q0 = {:?}",
            d.linear.equilibrium
        ),
    }
}
