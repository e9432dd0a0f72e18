//! ISO 2631-1 (1997), Annex A: the W_k frequency weighting of vertical seat acceleration, the
//! weighted RMS and the vibration dose value.
//!
//! W_k is the product of four continuous filters (s the Laplace variable, ωᵢ = 2π fᵢ):
//!
//! ```text
//! band limiting, high pass   H_h = s² / (s² + √2 ω₁ s + ω₁²)                    f₁ = 0.4 Hz
//! band limiting, low pass    H_l = ω₂² / (s² + √2 ω₂ s + ω₂²)                   f₂ = 100 Hz
//! a–v transition             H_t = (1 + s/ω₃) / (1 + s/(Q₄ ω₄) + s²/ω₄²)        f₃ = f₄ = 12.5 Hz, Q₄ = 0.63
//! upward step                H_s = (s² + ω₅ s/Q₅ + ω₅²) / (s² + ω₆ s/Q₆ + ω₆²)   f₅ = 2.37 Hz, Q₅ = 0.91,
//!                                                                               f₆ = 3.35 Hz, Q₆ = 0.91
//! ```
//!
//! realised here as a cascade of four second-order sections in state-space form and
//! discretized exactly for a signal held over each sample (the same matrix exponential as the
//! plant, [`discretize`]). Then
//!
//! ```text
//! a_w,rms = ( (1/T) ∫₀ᵀ a_w² dt )^½,    VDV = ( ∫₀ᵀ a_w⁴ dt )^¼.
//! ```
//!
//! The sampling rate should be well above f₂ (the default step, 1 ms, gives 1 kHz).

use super::SimError;
use super::closed_loop::discretize;
use nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::{PI, SQRT_2};

/// One section (b₂ s² + b₁ s + b₀) / (s² + a₁ s + a₀).
#[derive(Clone, Copy, Debug, PartialEq)]
struct BiquadSection {
    b: [f64; 3],
    a: [f64; 2],
}

impl BiquadSection {
    fn response(&self, s: Complex<f64>) -> Complex<f64> {
        let [b0, b1, b2] = self.b;
        let [a0, a1] = self.a;
        (s * s * b2 + s * b1 + b0) / (s * s + s * a1 + a0)
    }
}

/// A frequency weighting of ISO 2631-1.
#[derive(Clone, Debug, PartialEq)]
pub struct Weighting {
    sections: Vec<BiquadSection>,
}

impl Weighting {
    /// W_k: vertical (z-axis) acceleration at the seat.
    pub fn wk() -> Weighting {
        let w = |f: f64| 2.0 * PI * f;
        let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
        let (q4, q5, q6) = (0.63, 0.91, 0.91);
        Weighting {
            sections: vec![
                BiquadSection {
                    b: [0.0, 0.0, 1.0],
                    a: [w1 * w1, SQRT_2 * w1],
                },
                BiquadSection {
                    b: [w2 * w2, 0.0, 0.0],
                    a: [w2 * w2, SQRT_2 * w2],
                },
                // (1 + s/ω₃) ω₄² / (s² + ω₄ s/Q₄ + ω₄²)
                BiquadSection {
                    b: [w4 * w4, w4 * w4 / w3, 0.0],
                    a: [w4 * w4, w4 / q4],
                },
                BiquadSection {
                    b: [w5 * w5, w5 / q5, 1.0],
                    a: [w6 * w6, w6 / q6],
                },
            ],
        }
    }

    /// |W(j 2π f)|.
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        let s = Complex::new(0.0, 2.0 * PI * f_hz);
        self.sections
            .iter()
            .fold(Complex::new(1.0, 0.0), |acc, section| {
                acc * section.response(s)
            })
            .norm()
    }

    /// The cascade as one continuous state-space system (A, B, C, D), single input and output.
    pub fn state_space(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64) {
        let n = 2 * self.sections.len();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        // The signal entering section k: c_in · x + d_in · u.
        let mut c_in = DMatrix::<f64>::zeros(1, n);
        let mut d_in = 1.0;
        for (k, section) in self.sections.iter().enumerate() {
            let i = 2 * k;
            let [b0, b1, b2] = section.b;
            let [a0, a1] = section.a;
            // Controllable canonical form: ẋ₁ = x₂, ẋ₂ = −a₀x₁ − a₁x₂ + v,
            // out = (b₀ − b₂a₀) x₁ + (b₁ − b₂a₁) x₂ + b₂ v, v the section's input.
            a[(i, i + 1)] = 1.0;
            a[(i + 1, i)] = -a0;
            a[(i + 1, i + 1)] = -a1;
            for j in 0..n {
                a[(i + 1, j)] += c_in[(0, j)];
            }
            b[(i + 1, 0)] = d_in;
            let mut c_out = &c_in * b2;
            c_out[(0, i)] += b0 - b2 * a0;
            c_out[(0, i + 1)] += b1 - b2 * a1;
            c_in = c_out;
            d_in *= b2;
        }
        c.copy_from(&c_in);
        (a, b, c, d_in)
    }

    /// Filters a signal sampled every `h` seconds (held over each sample), from rest; an
    /// error where `h` is too long for the filter's exact discretization.
    pub fn apply(&self, signal: &[f64], h: f64) -> Result<Vec<f64>, SimError> {
        let (a, b, c, d) = self.state_space();
        let (phi, gamma) = discretize(&a, &b, h)?;
        let mut x = DVector::zeros(a.nrows());
        let mut out = Vec::with_capacity(signal.len());
        for &v in signal {
            out.push((&c * &x)[(0, 0)] + d * v);
            x = &phi * &x + &gamma * v;
        }
        Ok(out)
    }
}

/// RMS of a signal sampled uniformly.
pub fn rms(signal: &[f64]) -> f64 {
    if signal.is_empty() {
        return 0.0;
    }
    (signal.iter().map(|v| v * v).sum::<f64>() / signal.len() as f64).sqrt()
}

/// Largest absolute value.
pub fn peak(signal: &[f64]) -> f64 {
    signal.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Vibration dose value (∫ a⁴ dt)^¼ of a signal sampled every `h` seconds (m/s^1.75 for an
/// acceleration in m/s²).
pub fn vdv(signal: &[f64], h: f64) -> f64 {
    (signal.iter().map(|v| v.powi(4)).sum::<f64>() * h).powf(0.25)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 2631-1:1997 Table 3, W_k (factor × 1000) at one-third-octave frequencies; the
    /// filters above reproduce them to within 0.1 %, the table's rounding.
    const TABLE: [(f64, f64); 14] = [
        (0.5, 418.0),
        (1.0, 482.0),
        (2.0, 531.0),
        (2.5, 631.0),
        (4.0, 967.0),
        (5.0, 1039.0),
        (6.3, 1054.0),
        (8.0, 1036.0),
        (10.0, 988.0),
        (12.5, 902.0),
        (16.0, 768.0),
        (20.0, 636.0),
        (31.5, 405.0),
        (63.0, 186.0),
    ];

    #[test]
    fn wk_matches_the_tabulated_values() {
        let wk = Weighting::wk();
        for (f, table) in TABLE {
            let value = 1000.0 * wk.magnitude(f);
            assert!(
                (value / table - 1.0).abs() < 0.005,
                "W_k({f} Hz) = {value:.1}, table {table}"
            );
        }
    }

    #[test]
    fn state_space_realisation_has_the_same_frequency_response() {
        let wk = Weighting::wk();
        let (a, b, c, d) = wk.state_space();
        for f in [0.3, 1.0, 5.0, 40.0] {
            let s = Complex::new(0.0, 2.0 * PI * f);
            let n = a.nrows();
            let m = DMatrix::<Complex<f64>>::identity(n, n) * s - a.map(|v| Complex::new(v, 0.0));
            let x = crate::linalg::solve(&m, &b.map(|v| Complex::new(v, 0.0))).unwrap();
            let h = (c.map(|v| Complex::new(v, 0.0)) * x)[(0, 0)] + d;
            assert!((h.norm() / wk.magnitude(f) - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn discrete_filter_weights_a_sine_by_the_table_value() {
        // 5 Hz for 4 s at 1 kHz: after the transient the RMS ratio is W_k(5 Hz) ≈ 1.039.
        let h = 1e-3;
        let signal: Vec<f64> = (0..4000)
            .map(|k| (2.0 * PI * 5.0 * k as f64 * h).sin())
            .collect();
        let out = Weighting::wk().apply(&signal, h).unwrap();
        let ratio = rms(&out[2000..]) / rms(&signal[2000..]);
        assert!((ratio / 1.039 - 1.0).abs() < 0.02, "{ratio}");
    }

    #[test]
    fn vdv_of_a_unit_sine_over_one_second() {
        // ∫ sin⁴ over whole periods = 3/8 per second.
        let h = 1e-4;
        let signal: Vec<f64> = (0..10000)
            .map(|k| (2.0 * PI * 4.0 * k as f64 * h).sin())
            .collect();
        assert!((vdv(&signal, h) - 0.375f64.powf(0.25)).abs() < 1e-6);
        assert!((rms(&signal) - 0.5f64.sqrt()).abs() < 1e-9);
        assert_eq!(peak(&[-3.0, 2.0]), 3.0);
    }
}
