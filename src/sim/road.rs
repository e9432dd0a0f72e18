//! Road inputs: what the tyres roll over, as heights and height rates at each wheel in time.
//!
//! Every road is described at the front axle, per track (left and right); a rear wheel sees
//! its track delayed by τ = wheelbase / speed.
//!
//! * [`Bump`] — the speed breaker of the paper's Fig. 2: one (1 − cos) bump of height h and
//!   length l across the road, reached by the front wheels at t₀,
//!   `z(t) = h/2 · (1 − cos(2π v (t − t₀) / l))` for `0 ≤ v (t − t₀) ≤ l`, else 0.
//! * [`RandomRoad`] — ISO 8608: a displacement PSD `G_d(n) = G_d(n₀) (n / n₀)^(−w)` with
//!   n₀ = 0.1 cycle/m, waviness w = 2 and `G_d(n₀)` the geometric mean of the class (A: 16·10⁻⁶
//!   m³, ×4 per class up to H), realised as a sum of cosines
//!   `z(x) = Σᵢ √(2 G_d(nᵢ) Δnᵢ) cos(2π nᵢ x + φᵢ)` over log-spaced spatial frequencies in the
//!   standard's band 0.011–2.83 cycle/m, with phases φᵢ uniform on [0, 2π) from a seeded
//!   [`SplitMix64`]. The two tracks have independent phases (coherence zero: the usual
//!   conservative assumption, which excites roll the most); at speed v, x = v t.
//! * [`Sweep`] — a logarithmic sine sweep of amplitude a from f₀ to f₁ over the duration T,
//!   the same on both tracks: `z(t) = a sin(2π f₀ T (k^(t/T) − 1) / ln k)`, k = f₁/f₀.
//!
//! Heights and rates are both analytic, so models whose disturbance vector includes the road
//! rates (tyre damping) get exact rates, not finite differences.
//!
//! A scenario that is not a road, [`Step`], drives disturbances that are not road heights (a
//! torque, a wind force): a (1 − cos) ramp of rise time T_r from 0 to each one's amplitude A,
//! `d(t) = A/2 · (1 − cos(π (t − t₀) / T_r))` for `0 ≤ t − t₀ ≤ T_r`, A after.
//!
//! [`InputMapping`] says what drives each disturbance of a model ([`InputSource`]): the road
//! at a [`RoadPoint`] (a distance behind the front axle and a track), a step, or nothing. The
//! points come from the spec's `road = { behind, track }` declarations; in a spec that declares
//! none, from the name rules of [`wheel_of`]: a suffix `_FL`, `_FR`, `_RL`, `_RR` names a
//! corner of a full car; `_F` and `_R` (half car in pitch) an axle on the left track; a name
//! with no corner suffix (quarter car) the front left wheel; a rear wheel is the
//! `[simulation] wheelbase` behind the front one.

use std::fmt;

/// Which axle a wheel is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axle {
    /// The front axle: sees the road first.
    Front,
    /// The rear axle: sees the road a wheelbase later.
    Rear,
}

/// Which track a wheel runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Left track.
    Left,
    /// Right track.
    Right,
}

/// A wheel position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wheel {
    /// Front or rear.
    pub axle: Axle,
    /// Left or right.
    pub side: Side,
}

impl fmt::Display for Wheel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let axle = match self.axle {
            Axle::Front => "F",
            Axle::Rear => "R",
        };
        let side = match self.side {
            Side::Left => "L",
            Side::Right => "R",
        };
        write!(f, "{axle}{side}")
    }
}

/// A point where a wheel meets the road.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadPoint {
    /// Distance behind the front axle (m).
    pub behind: f64,
    /// The track.
    pub side: Side,
    /// How plots name it (`FL`, or `left, 2.4 m behind`).
    pub label: String,
}

impl RoadPoint {
    /// The point of a wheel under the name rules, a rear wheel `wheelbase` behind the front.
    pub fn of_wheel(wheel: Wheel, wheelbase: f64) -> RoadPoint {
        RoadPoint {
            behind: match wheel.axle {
                Axle::Front => 0.0,
                Axle::Rear => wheelbase,
            },
            side: wheel.side,
            label: wheel.to_string(),
        }
    }

    /// A declared point.
    pub fn declared(behind: f64, side: Side) -> RoadPoint {
        let track = match side {
            Side::Left => "left",
            Side::Right => "right",
        };
        RoadPoint {
            behind,
            side,
            label: if behind == 0.0 {
                format!("{track}, front axle")
            } else {
                format!("{track}, {behind} m behind")
            },
        }
    }
}

/// Errors of road construction and mapping.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoadError {
    /// A parameter of a road is out of range.
    #[error("{0}")]
    Parameter(String),
    /// An ISO 8608 class that does not exist.
    #[error("unknown ISO 8608 road class `{0}`; expected one of A, B, C, D, E, F, G, H")]
    Class(String),
    /// The model has rear wheels but no wheelbase was given.
    #[error(
        "the disturbance `{0}` is under a rear wheel by its name but no wheelbase is known; \
         expected `wheelbase = \"...\"` in the spec's [simulation] section (e.g. \"L1 + L2\"), \
         or `road = {{ behind = \"...\" }}` on every road input"
    )]
    NoWheelbase(String),
}

/// SplitMix64 (Steele, Lea and Flood 2014): a tiny, fast, well-mixed 64-bit generator, used so
/// that a random road is reproducible from its seed on every platform and version.
#[derive(Clone, Debug)]
pub(crate) struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator from a seed.
    pub(crate) fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1) with 53 random bits.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The speed breaker of Fig. 2.
#[derive(Clone, Debug, PartialEq)]
pub struct Bump {
    /// Height h (m).
    pub height: f64,
    /// Length l along the road (m).
    pub length: f64,
    /// Time t₀ at which the front wheels reach it (s).
    pub start: f64,
}

impl Default for Bump {
    fn default() -> Self {
        Bump {
            height: 0.1,
            length: 0.6,
            start: 0.2,
        }
    }
}

/// ISO 8608 road classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoadClass {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl RoadClass {
    /// All classes, A to H.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// Parses `A`…`H` (either case).
    pub fn parse(text: &str) -> Result<RoadClass, RoadError> {
        let upper = text.trim().to_ascii_uppercase();
        RoadClass::ALL
            .iter()
            .find(|c| c.letter().to_string() == upper)
            .copied()
            .ok_or_else(|| RoadError::Class(text.to_string()))
    }

    /// The class letter.
    pub fn letter(self) -> char {
        (b'A' + self as u8) as char
    }

    /// Geometric mean of G_d(n₀) for the class, m³ (A: 16·10⁻⁶, ×4 per class).
    pub fn psd_at_n0(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }
}

/// Reference spatial frequency of ISO 8608, cycle/m.
pub(crate) const ISO8608_N0: f64 = 0.1;
/// Waviness of the ISO 8608 classes.
pub(crate) const ISO8608_WAVINESS: f64 = 2.0;
/// Spatial frequency band of the standard, cycle/m.
pub(crate) const ISO8608_BAND: (f64, f64) = (0.011, 2.83);

/// An ISO 8608 random road, two tracks.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomRoad {
    /// The class.
    pub class: RoadClass,
    /// Seed of the phases.
    pub seed: u64,
    /// Number of cosines per track.
    pub components: usize,
    /// Spatial frequencies nᵢ (cycle/m).
    frequencies: Vec<f64>,
    /// Amplitudes √(2 G_d(nᵢ) Δnᵢ) (m).
    amplitudes: Vec<f64>,
    /// Phases, left track.
    phases_left: Vec<f64>,
    /// Phases, right track.
    phases_right: Vec<f64>,
}

impl RandomRoad {
    /// A road of a class from a seed, with `components` cosines per track in the standard's
    /// band (log-spaced; each covers the band between the geometric midpoints to its
    /// neighbours).
    pub fn new(class: RoadClass, seed: u64, components: usize) -> Result<RandomRoad, RoadError> {
        if components < 2 {
            return Err(RoadError::Parameter(format!(
                "an ISO 8608 road needs at least 2 components, got {components}"
            )));
        }
        let (low, high) = ISO8608_BAND;
        let ratio = (high / low).ln() / (components - 1) as f64;
        let frequencies: Vec<f64> = (0..components)
            .map(|i| low * (ratio * i as f64).exp())
            .collect();
        let half = (ratio / 2.0).exp();
        let amplitudes = frequencies
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let lower = if i == 0 { n } else { n / half };
                let upper = if i + 1 == components { n } else { n * half };
                let psd = class.psd_at_n0() * (n / ISO8608_N0).powf(-ISO8608_WAVINESS);
                (2.0 * psd * (upper - lower)).sqrt()
            })
            .collect();
        let mut rng = SplitMix64::new(seed);
        let mut phases = || -> Vec<f64> {
            (0..components)
                .map(|_| 2.0 * std::f64::consts::PI * rng.next_f64())
                .collect()
        };
        let phases_left = phases();
        let phases_right = phases();
        Ok(RandomRoad {
            class,
            seed,
            components,
            frequencies,
            amplitudes,
            phases_left,
            phases_right,
        })
    }

    /// Height and slope dz/dx of a track at distance `x` (m).
    pub fn profile(&self, side: Side, x: f64) -> (f64, f64) {
        let phases = match side {
            Side::Left => &self.phases_left,
            Side::Right => &self.phases_right,
        };
        let mut height = 0.0;
        let mut slope = 0.0;
        for ((n, a), phi) in self.frequencies.iter().zip(&self.amplitudes).zip(phases) {
            let k = 2.0 * std::f64::consts::PI * n;
            let (s, c) = (k * x + phi).sin_cos();
            height += a * c;
            slope -= a * k * s;
        }
        (height, slope)
    }

    /// The variance of the realised profile, Σ aᵢ²/2 (m²).
    pub fn variance(&self) -> f64 {
        self.amplitudes.iter().map(|a| a * a / 2.0).sum()
    }
}

/// A logarithmic sine sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// Amplitude (m).
    pub amplitude: f64,
    /// Start frequency (Hz).
    pub start_hz: f64,
    /// End frequency (Hz).
    pub end_hz: f64,
    /// Sweep duration at the front wheels (s).
    pub duration: f64,
}

impl Sweep {
    /// Height and rate at time `t` after the front wheels start the sweep.
    pub fn at(&self, t: f64) -> (f64, f64) {
        if t < 0.0 || t > self.duration {
            return (0.0, 0.0);
        }
        let two_pi = 2.0 * std::f64::consts::PI;
        let k = self.end_hz / self.start_hz;
        let (phase, frequency) = if (k - 1.0).abs() < 1e-12 {
            (two_pi * self.start_hz * t, self.start_hz)
        } else {
            let ln_k = k.ln();
            let growth = (ln_k * t / self.duration).exp();
            (
                two_pi * self.start_hz * self.duration * (growth - 1.0) / ln_k,
                self.start_hz * growth,
            )
        };
        let (s, c) = phase.sin_cos();
        (self.amplitude * s, self.amplitude * two_pi * frequency * c)
    }
}

/// What the road is.
#[derive(Clone, Debug, PartialEq)]
pub enum RoadProfile {
    /// A speed breaker across the road.
    Bump(Bump),
    /// An ISO 8608 random road.
    Random(RandomRoad),
    /// A sine sweep on both tracks.
    Sweep(Sweep),
}

/// A road driven at a constant speed by a vehicle with a given wheelbase.
#[derive(Clone, Debug, PartialEq)]
pub struct Road {
    /// The profile.
    pub profile: RoadProfile,
    /// Speed v (m/s).
    pub speed: f64,
    /// Wheelbase (m), if the vehicle has rear wheels.
    pub wheelbase: Option<f64>,
}

impl Road {
    /// A road; checks that the numbers make sense.
    pub fn new(
        profile: RoadProfile,
        speed: f64,
        wheelbase: Option<f64>,
    ) -> Result<Road, RoadError> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(RoadError::Parameter(format!(
                    "{what} is {v}; expected a finite number > 0"
                )))
            }
        };
        positive("the speed", speed)?;
        if let Some(wb) = wheelbase {
            positive("the wheelbase", wb)?;
        }
        match &profile {
            RoadProfile::Bump(b) => {
                positive("the bump height", b.height)?;
                positive("the bump length", b.length)?;
                if !(b.start.is_finite() && b.start >= 0.0) {
                    return Err(RoadError::Parameter(format!(
                        "the bump start time is {}; expected a finite number ≥ 0",
                        b.start
                    )));
                }
            }
            RoadProfile::Random(_) => {}
            RoadProfile::Sweep(s) => {
                positive("the sweep amplitude", s.amplitude)?;
                positive("the sweep start frequency", s.start_hz)?;
                positive("the sweep end frequency", s.end_hz)?;
                positive("the sweep duration", s.duration)?;
            }
        }
        Ok(Road {
            profile,
            speed,
            wheelbase,
        })
    }

    /// The delay of a point behind the front axle (s).
    pub fn delay(&self, point: &RoadPoint) -> f64 {
        point.behind / self.speed
    }

    /// Height (m) and rate (m/s) of the road at a point at time `t`.
    pub fn at(&self, point: &RoadPoint, t: f64) -> (f64, f64) {
        let t = t - self.delay(point);
        match &self.profile {
            RoadProfile::Bump(b) => {
                let duration = b.length / self.speed;
                let s = t - b.start;
                if !(0.0..=duration).contains(&s) {
                    return (0.0, 0.0);
                }
                let omega = 2.0 * std::f64::consts::PI / duration;
                let (sin, cos) = (omega * s).sin_cos();
                (b.height / 2.0 * (1.0 - cos), b.height / 2.0 * omega * sin)
            }
            RoadProfile::Random(r) => {
                let (height, slope) = r.profile(point.side, self.speed * t);
                (height, slope * self.speed)
            }
            RoadProfile::Sweep(s) => s.at(t),
        }
    }

    /// A short description for plots and reports.
    pub fn describe(&self) -> String {
        match &self.profile {
            RoadProfile::Bump(b) => format!(
                "speed breaker {} m high, {} m long, at {} m/s",
                b.height, b.length, self.speed
            ),
            RoadProfile::Random(r) => format!(
                "ISO 8608 class {} random road (seed {}) at {} m/s",
                r.class.letter(),
                r.seed,
                self.speed
            ),
            RoadProfile::Sweep(s) => format!(
                "sine sweep {} m, {}–{} Hz over {} s",
                s.amplitude, s.start_hz, s.end_hz, s.duration
            ),
        }
    }
}

/// A step of the disturbances that are not road inputs: a (1 − cos) ramp (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// When the ramps start (s).
    pub start: f64,
    /// Rise time T_r (s).
    pub rise: f64,
}

impl Step {
    /// Value and rate at time `t` of a step to `amplitude`.
    pub fn at(&self, amplitude: f64, t: f64) -> (f64, f64) {
        let s = t - self.start;
        if s <= 0.0 {
            return (0.0, 0.0);
        }
        if s >= self.rise {
            return (amplitude, 0.0);
        }
        let omega = std::f64::consts::PI / self.rise;
        let (sin, cos) = (omega * s).sin_cos();
        (amplitude / 2.0 * (1.0 - cos), amplitude / 2.0 * omega * sin)
    }
}

/// What a scenario excites: the road (under the road inputs) or steps of disturbances.
#[derive(Clone, Debug, PartialEq)]
pub enum Excitation {
    /// A road driven at a speed.
    Road(Road),
    /// Steps of the disturbances.
    Step {
        /// Start and rise time.
        step: Step,
        /// What is stepped to what, for descriptions: `tau_d to 0.5 N m`, in the settings'
        /// order.
        targets: Vec<String>,
    },
}

impl Excitation {
    /// A short description for plots and reports.
    pub fn describe(&self) -> String {
        match self {
            Excitation::Road(road) => road.describe(),
            Excitation::Step { step, targets } => format!(
                "steps of {} at {} s (rise time {} s)",
                targets.join(", "),
                step.start,
                step.rise
            ),
        }
    }

    /// The road, if the scenario is one.
    pub fn road(&self) -> Option<&Road> {
        match self {
            Excitation::Road(road) => Some(road),
            Excitation::Step { .. } => None,
        }
    }
}

/// What drives one disturbance in a scenario.
#[derive(Clone, Debug, PartialEq)]
pub enum InputSource {
    /// The road at a point (a road scenario).
    Road(RoadPoint),
    /// A step to this value, in the disturbance's unit (the step scenario).
    Step(f64),
    /// Nothing: held at 0.
    Zero,
}

/// What drives each disturbance of a model, and whether the model's disturbance vector w also
/// carries the rates.
#[derive(Clone, Debug, PartialEq)]
pub struct InputMapping {
    /// Per disturbance (in model order): its name and source.
    pub sources: Vec<(String, InputSource)>,
    /// Whether w = [d; ḋ] rather than w = d.
    pub includes_rates: bool,
}

impl InputMapping {
    /// Length of w.
    pub fn len(&self) -> usize {
        self.sources.len() * if self.includes_rates { 2 } else { 1 }
    }

    /// Whether the model has no disturbances.
    pub fn is_empty(&self) -> bool {
        self.sources.is_empty()
    }

    /// The disturbances the scenario drives (not held at 0), by index.
    pub fn driven(&self) -> Vec<usize> {
        (0..self.sources.len())
            .filter(|&i| self.sources[i].1 != InputSource::Zero)
            .collect()
    }

    /// Fills w(t) for the model: values, then rates if the model takes them.
    pub fn sample(&self, excitation: &Excitation, t: f64, w: &mut [f64]) {
        let n = self.sources.len();
        for (i, (_, source)) in self.sources.iter().enumerate() {
            let (value, rate) = match (source, excitation) {
                (InputSource::Road(point), Excitation::Road(road)) => road.at(point, t),
                (InputSource::Step(amplitude), Excitation::Step { step, .. }) => {
                    step.at(*amplitude, t)
                }
                _ => (0.0, 0.0),
            };
            w[i] = value;
            if self.includes_rates {
                w[n + i] = rate;
            }
        }
    }
}

/// The wheel a disturbance named `name` is under.
pub(crate) fn wheel_of(name: &str) -> Wheel {
    let suffix = name.rsplit('_').next().unwrap_or("");
    let (axle, side) = match (name.contains('_'), suffix) {
        (true, "FL") => (Axle::Front, Side::Left),
        (true, "FR") => (Axle::Front, Side::Right),
        (true, "RL") => (Axle::Rear, Side::Left),
        (true, "RR") => (Axle::Rear, Side::Right),
        (true, "F") => (Axle::Front, Side::Left),
        (true, "R") => (Axle::Rear, Side::Left),
        _ => (Axle::Front, Side::Left),
    };
    Wheel { axle, side }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bump_road() -> Road {
        Road::new(RoadProfile::Bump(Bump::default()), 5.0, Some(2.4)).unwrap()
    }

    #[test]
    fn bump_peaks_at_its_height_midway_and_rear_follows_a_wheelbase_later() {
        let road = bump_road();
        let front = RoadPoint::declared(0.0, Side::Left);
        let rear = RoadPoint::of_wheel(wheel_of("zr_RR"), 2.4);
        // 0.6 m at 5 m/s: 0.12 s long, centred at 0.26 s; the rear 2.4/5 = 0.48 s later.
        assert_eq!(road.at(&front, 0.1), (0.0, 0.0));
        assert!((road.at(&front, 0.26).0 - 0.1).abs() < 1e-12);
        assert!(road.at(&front, 0.26).1.abs() < 1e-9);
        assert!((road.at(&rear, 0.74).0 - 0.1).abs() < 1e-12);
        assert_eq!(road.at(&rear, 0.5), (0.0, 0.0));
        assert_eq!(road.at(&front, 0.33), (0.0, 0.0));
        // A wheel declared 1.2 m behind meets the bump 0.24 s after the front ones.
        let middle = RoadPoint::declared(1.2, Side::Right);
        assert!((road.at(&middle, 0.5).0 - 0.1).abs() < 1e-12);
    }

    #[test]
    fn bump_rate_is_the_derivative_of_its_height() {
        let road = bump_road();
        let wheel = RoadPoint::of_wheel(wheel_of("zr_FR"), 2.4);
        for t in [0.21, 0.25, 0.3] {
            let h = 1e-6;
            let numeric = (road.at(&wheel, t + h).0 - road.at(&wheel, t - h).0) / (2.0 * h);
            assert!((numeric - road.at(&wheel, t).1).abs() < 1e-5);
        }
    }

    #[test]
    fn step_ramps_to_its_amplitude_with_the_derivative_as_rate() {
        let step = Step {
            start: 0.2,
            rise: 0.05,
        };
        assert_eq!(step.at(3.0, 0.1), (0.0, 0.0));
        assert_eq!(step.at(3.0, 0.3), (3.0, 0.0));
        assert!((step.at(3.0, 0.225).0 - 1.5).abs() < 1e-12);
        for t in [0.201, 0.23, 0.249] {
            let h = 1e-7;
            let numeric = (step.at(3.0, t + h).0 - step.at(3.0, t - h).0) / (2.0 * h);
            assert!((numeric - step.at(3.0, t).1).abs() < 1e-5 * (1.0 + numeric.abs()));
        }
    }

    #[test]
    fn corner_suffixes_map_onto_wheels() {
        assert_eq!(wheel_of("zr_RL").to_string(), "RL");
        assert_eq!(wheel_of("zr_FR").to_string(), "FR");
        assert_eq!(wheel_of("zr_F").to_string(), "FL");
        assert_eq!(wheel_of("zr_R").to_string(), "RL");
        assert_eq!(wheel_of("zr").to_string(), "FL");
        assert_eq!(wheel_of("zr_FRONT").to_string(), "FL");
    }

    #[test]
    fn iso8608_classes_have_the_standard_psd_and_variance() {
        assert_eq!(RoadClass::parse("c").unwrap(), RoadClass::C);
        assert!((RoadClass::C.psd_at_n0() - 256e-6).abs() < 1e-15);
        assert!((RoadClass::H.psd_at_n0() - 262144e-6).abs() < 1e-12);
        assert!(RoadClass::parse("I").is_err());
        // The variance of G_d(n0)(n/n0)^-2 over [n_l, n_u] is G_d(n0) n0² (1/n_l − 1/n_u).
        let road = RandomRoad::new(RoadClass::C, 7, 400).unwrap();
        let (low, high) = ISO8608_BAND;
        let exact = 256e-6 * 0.01 * (1.0 / low - 1.0 / high);
        assert!(
            (road.variance() / exact - 1.0).abs() < 0.02,
            "{} vs {exact}",
            road.variance()
        );
    }

    #[test]
    fn random_road_is_reproducible_from_its_seed_and_tracks_differ() {
        let a = RandomRoad::new(RoadClass::B, 42, 100).unwrap();
        let b = RandomRoad::new(RoadClass::B, 42, 100).unwrap();
        let c = RandomRoad::new(RoadClass::B, 43, 100).unwrap();
        assert_eq!(a.profile(Side::Left, 3.0), b.profile(Side::Left, 3.0));
        assert_ne!(a.profile(Side::Left, 3.0), c.profile(Side::Left, 3.0));
        assert_ne!(a.profile(Side::Left, 3.0), a.profile(Side::Right, 3.0));
        let mut rng = SplitMix64::new(0);
        // Reference value of SplitMix64 seeded with 0.
        assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn sweep_rate_is_the_derivative_of_its_height() {
        let sweep = Sweep {
            amplitude: 0.01,
            start_hz: 0.5,
            end_hz: 20.0,
            duration: 10.0,
        };
        for t in [0.3, 4.0, 9.5] {
            let h = 1e-7;
            let numeric = (sweep.at(t + h).0 - sweep.at(t - h).0) / (2.0 * h);
            assert!((numeric - sweep.at(t).1).abs() < 1e-5 * (1.0 + numeric.abs()));
        }
    }
}
