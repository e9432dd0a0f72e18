//! The record of the synthesized controllers that `ridegen generate` embeds:
//! `DIR/designs/MODEL.toml`, written beside the generated code and read back by the next
//! `generate`.
//!
//! # Why a record
//!
//! The controllers come from numerical solvers whose last digits depend on the machine (its
//! BLAS kernels). Committing the designs makes the generated code a deterministic function of
//! committed text: `generate` reads the record instead of solving again while the spec is
//! unchanged (the record carries a digest of the spec's bytes), so `generate --check` compares
//! text exactly on every machine. `--resynthesize` solves again and rewrites the record; a
//! test re-synthesizes and checks that the fresh designs are equivalent to the recorded ones
//! within tolerances that hold on any CPU.
//!
//! # Format
//!
//! TOML with ridegen's banner as its first line (so that [`super::sync`] treats it like every
//! generated file), then
//!
//! ```text
//! spec_digest = "…"            FNV-1a 64 of the spec file's bytes, hex
//! operating_point = "…"        the operating point designed at (specs that declare them)
//! [state_feedback]             method, gamma, gamma_optimal, verified_hinf, K = [[…], …]
//!                              or error = "why the design failed"
//! [output_feedback]            method, gamma, gamma_optimal, verified_hinf, Ac, Bc, Cc, Dc
//!                              or error = "…"; absent without measured outputs
//! [robust_state_feedback]      method, gamma, gamma_optimal, verified_hinf (the largest
//!                              vertex norm), K = […] (u = K x) or Ac, Bc, Cc, Dc (the dynamic
//!                              state feedback ẋc = Ac xc + Bc x, u = Cc xc + Dc x that runs
//!                              the weights' filters), or error = "…"; absent without
//!                              [synthesis.robust]
//! ```
//!
//! Numbers are written in Rust's shortest round-trip form, so reading a record gives the
//! controller bit for bit.
//!
//! A record that is not of this form (edited by hand, say) is refused with the place in it,
//! `FILE:LINE:COLUMN: …` ([`Designs::parse`], and [`Designs::check_shapes`] for a matrix of
//! the wrong shape for the model).

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::BANNER_MARKER;
use crate::control::Controller;
use crate::spec::SourceText;
use crate::synthesis::{RobustSynthesis, Synthesis};
use toml::de::{DeTable, DeValue};

/// The record of one synthesized design, or why it failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignRecord {
    /// The method used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// The guaranteed level γ (‖T_zw‖∞ ≤ γ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// The optimal level γ* the controller is backed off from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_optimal: Option<f64>,
    /// The independently verified closed-loop norm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verified_hinf: Option<f64>,
    /// Why the design failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// u = Kx (state feedback).
    #[serde(rename = "K", default, skip_serializing_if = "Option::is_none")]
    pub k: Option<Vec<Vec<f64>>>,
    /// ẋc = Ac xc + Bc y, u = Cc xc + Dc y (output feedback).
    #[serde(rename = "Ac", default, skip_serializing_if = "Option::is_none")]
    pub ac: Option<Vec<Vec<f64>>>,
    /// Bc.
    #[serde(rename = "Bc", default, skip_serializing_if = "Option::is_none")]
    pub bc: Option<Vec<Vec<f64>>>,
    /// Cc.
    #[serde(rename = "Cc", default, skip_serializing_if = "Option::is_none")]
    pub cc: Option<Vec<Vec<f64>>>,
    /// Dc.
    #[serde(rename = "Dc", default, skip_serializing_if = "Option::is_none")]
    pub dc: Option<Vec<Vec<f64>>>,
}

/// The record of a spec's designs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Designs {
    /// FNV-1a 64 of the spec file's bytes, hex: the record is stale when it differs.
    pub spec_digest: String,
    /// The operating point the designs are about, for a spec that declares operating points
    /// (the record is stale for another one); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operating_point: Option<String>,
    /// The state feedback.
    pub state_feedback: DesignRecord,
    /// The output feedback, if the model has measured outputs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_feedback: Option<DesignRecord>,
    /// The robust state feedback, if the spec declares `[synthesis.robust]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_state_feedback: Option<DesignRecord>,
}

/// Errors reading a designs record.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum RecordError {
    /// Not a TOML record of this form.
    #[error("{}: not a ridegen designs record: {message}", .path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Not a TOML record of this form, at a place in the file.
    #[error("{location}: not a ridegen designs record: {message}")]
    At {
        /// Where: `FILE:LINE:COLUMN`.
        location: crate::spec::Location,
        /// What is wrong; expected what.
        message: String,
    },
}

/// The sections of a record that hold a controller, with their field in [`Designs`].
const SECTIONS: [&str; 3] = ["state_feedback", "output_feedback", "robust_state_feedback"];

/// The byte offset of `[section].key` in the record's text (of its row `row`, if given), or
/// of `[section]` without a key; the start of the file where the text has no such place.
fn offset_of(tree: &DeTable<'_>, section: &str, key: Option<&str>, row: Option<usize>) -> usize {
    let Some(table) = tree.get(section) else {
        return 0;
    };
    let DeValue::Table(entries) = table.get_ref() else {
        return table.span().start;
    };
    let Some(value) = key.and_then(|key| entries.get(key)) else {
        return table.span().start;
    };
    match (value.get_ref(), row) {
        (DeValue::Array(rows), Some(i)) if i < rows.len() => rows[i].span().start,
        _ => value.span().start,
    }
}

/// FNV-1a 64 of `bytes`, as 16 hex digits: a digest that identifies a spec's text.
pub(crate) fn digest(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The path of a model's record under an output directory, relative to it.
pub fn record_path(model: &str) -> PathBuf {
    Path::new("designs").join(format!("{model}.toml"))
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// What is wrong with a matrix's rows, if anything: the row (0-based) and the message.
fn malformed_rows(rows: &[Vec<f64>], what: &str) -> Option<(usize, String)> {
    let ncols = rows.first().map_or(0, Vec::len);
    if let Some(i) = rows.iter().position(|r| r.len() != ncols) {
        return Some((
            i,
            format!(
                "row {} of {what} has {}, row 1 has {ncols}; expected rows of equal length",
                i + 1,
                crate::wording::count(rows[i].len(), "entry")
            ),
        ));
    }
    rows.iter()
        .position(|r| r.iter().any(|v| !v.is_finite()))
        .map(|i| {
            (
                i,
                format!(
                    "row {} of {what} has a number that is not finite; expected finite numbers",
                    i + 1
                ),
            )
        })
}

fn matrix(rows: &[Vec<f64>], what: &str, path: &Path) -> Result<DMatrix<f64>, RecordError> {
    if let Some((_, message)) = malformed_rows(rows, what) {
        return Err(RecordError::Malformed {
            path: path.to_path_buf(),
            message,
        });
    }
    let ncols = rows.first().map_or(0, Vec::len);
    Ok(DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
}

impl Designs {
    /// The record of a (realizable) synthesis of the spec whose bytes have `spec_digest`,
    /// about `operating_point` (`None` for a spec that declares none).
    pub fn of(
        synthesis: &Synthesis,
        spec_digest: String,
        operating_point: Option<String>,
    ) -> Designs {
        let state_feedback = match &synthesis.state_feedback {
            Ok(sf) => DesignRecord {
                method: Some(sf.method.to_string()),
                gamma: Some(sf.design.gamma),
                gamma_optimal: Some(sf.design.gamma_reached),
                verified_hinf: Some(sf.design.closed_loop_norm),
                k: Some(rows(&sf.design.k)),
                ..DesignRecord::failed(None)
            },
            Err(e) => DesignRecord::failed(Some(e.to_string())),
        };
        let output_feedback = synthesis.output_feedback.as_ref().map(|r| match r {
            Ok(of) => DesignRecord {
                method: Some(of.method.to_string()),
                gamma: Some(of.design.gamma),
                gamma_optimal: Some(of.design.gamma_reached),
                verified_hinf: Some(of.design.closed_loop_norm),
                ac: Some(rows(&of.design.ac)),
                bc: Some(rows(&of.design.bc)),
                cc: Some(rows(&of.design.cc)),
                dc: Some(rows(&of.design.dc)),
                ..DesignRecord::failed(None)
            },
            Err(e) => DesignRecord::failed(Some(e.to_string())),
        });
        Designs {
            spec_digest,
            operating_point,
            state_feedback,
            output_feedback,
            robust_state_feedback: None,
        }
    }

    /// The record with the robust state feedback: its verified design and exported
    /// controller ([`crate::synthesis::robust_controller`]), or why it failed.
    pub fn with_robust(
        mut self,
        robust: Result<(&RobustSynthesis, &Controller), String>,
    ) -> Designs {
        self.robust_state_feedback = Some(match robust {
            Ok((result, controller)) => {
                let design = &result.design;
                let verified = design
                    .vertices
                    .iter()
                    .map(|v| v.closed_loop_norm)
                    .fold(0.0f64, f64::max);
                let mut record = DesignRecord {
                    method: Some(format!(
                        "robust LMI state feedback (one Lyapunov matrix for {})",
                        crate::wording::count(design.vertices.len(), "vertex")
                    )),
                    gamma: Some(design.gamma),
                    gamma_optimal: Some(design.gamma_reached),
                    verified_hinf: Some(verified),
                    ..DesignRecord::failed(None)
                };
                match controller {
                    Controller::StateFeedback { k } => record.k = Some(rows(k)),
                    Controller::OutputFeedback { ac, bc, cc, dc }
                    | Controller::DynamicStateFeedback { ac, bc, cc, dc } => {
                        record.ac = Some(rows(ac));
                        record.bc = Some(rows(bc));
                        record.cc = Some(rows(cc));
                        record.dc = Some(rows(dc));
                    }
                }
                record
            }
            Err(why) => DesignRecord::failed(Some(why)),
        });
        self
    }

    /// The record of a synthesis that failed as a whole (both designs fail for `why`).
    pub fn of_failure(why: &str, spec_digest: String, operating_point: Option<String>) -> Designs {
        Designs {
            spec_digest,
            operating_point,
            state_feedback: DesignRecord::failed(Some(why.to_string())),
            output_feedback: Some(DesignRecord::failed(Some(why.to_string()))),
            robust_state_feedback: None,
        }
    }

    /// The record as the text of a generated file, with the banner line `banner`.
    pub fn to_text(&self, banner: &str) -> String {
        let body = toml::to_string(self).expect("a record of numbers and strings serializes");
        format!("{banner}\n{body}")
    }

    /// Reads a record's text (from `path`, for messages): TOML of the form above, every
    /// matrix with rows of equal length and finite numbers. Errors are located in the text.
    pub fn parse(text: &str, path: &Path) -> Result<Designs, RecordError> {
        let source = SourceText::new(path.display().to_string(), text);
        let at = |offset: usize, message: String| RecordError::At {
            location: source.location(offset),
            message,
        };
        if !text
            .lines()
            .next()
            .is_some_and(|l| l.contains(BANNER_MARKER))
        {
            return Err(at(
                0,
                format!(
                    "its first line has no `{BANNER_MARKER}` banner; expected the record that \
                     `ridegen generate` writes"
                ),
            ));
        }
        let designs: Designs = toml::from_str(text).map_err(|e| {
            at(
                e.span().map_or(0, |s| s.start),
                e.message().trim().to_string(),
            )
        })?;
        let tree = DeTable::parse(text).map_err(|e| at(0, e.message().trim().to_string()))?;
        for (section, record) in SECTIONS.iter().zip(designs.records()) {
            let Some(record) = record else { continue };
            for (key, rows) in record.matrices() {
                if let Some((row, message)) = malformed_rows(rows, &format!("[{section}] {key}")) {
                    return Err(at(
                        offset_of(tree.get_ref(), section, Some(key), Some(row)),
                        message,
                    ));
                }
            }
        }
        Ok(designs)
    }

    /// The records of the three designs, in the order of [`SECTIONS`].
    fn records(&self) -> [Option<&DesignRecord>; 3] {
        [
            Some(&self.state_feedback),
            self.output_feedback.as_ref(),
            self.robust_state_feedback.as_ref(),
        ]
    }

    /// Checks the record's controllers against a model with `states` states, `controls`
    /// controls and `measured` measured outputs; a matrix of another shape is an error at its
    /// place in `text`, the record's text (from `path`): the first one ([`Designs::shape_errors`]).
    pub fn check_shapes(
        &self,
        text: &str,
        path: &Path,
        sizes: (usize, usize, usize),
    ) -> Result<(), RecordError> {
        match self
            .shape_errors(text, path, sizes)?
            .into_iter()
            .flatten()
            .next()
        {
            Some(mismatch) => Err(mismatch),
            None => Ok(()),
        }
    }

    /// Each design's controller checked as by [`Designs::check_shapes`], in the order of the
    /// record's sections (state feedback, output feedback, robust state feedback): `None`
    /// where it fits or there is none, else the located error of its first matrix that does
    /// not fit.
    pub fn shape_errors(
        &self,
        text: &str,
        path: &Path,
        (states, controls, measured): (usize, usize, usize),
    ) -> Result<[Option<RecordError>; 3], RecordError> {
        let (sf, of) = self.controllers(path)?;
        let robust = self.robust_controller(path)?;
        let mut errors = [None, None, None];
        for ((section, controller), error) in SECTIONS.iter().zip([sf, of, robust]).zip(&mut errors)
        {
            let Some(controller) = controller else {
                continue;
            };
            if let Err(mismatch) = controller.with_model_shapes(states, controls, measured) {
                let source = SourceText::new(path.display().to_string(), text);
                let tree = DeTable::parse(text).map_err(|e| RecordError::Malformed {
                    path: path.to_path_buf(),
                    message: e.message().trim().to_string(),
                })?;
                *error = Some(RecordError::At {
                    location: source.location(offset_of(
                        tree.get_ref(),
                        section,
                        Some(mismatch.matrix),
                        None,
                    )),
                    message: format!(
                        "[{section}] {} is {}×{}; expected {}×{} for this model ({})",
                        mismatch.matrix,
                        mismatch.got.0,
                        mismatch.got.1,
                        mismatch.expected.0,
                        mismatch.expected.1,
                        crate::wording::model_sizes(states, controls, measured)
                    ),
                });
            }
        }
        Ok(errors)
    }

    /// The controllers of the record (state feedback, output feedback), those that exist.
    pub fn controllers(
        &self,
        path: &Path,
    ) -> Result<(Option<Controller>, Option<Controller>), RecordError> {
        let sf = match &self.state_feedback.k {
            Some(k) => Some(Controller::StateFeedback {
                k: matrix(k, "K", path)?,
            }),
            None => None,
        };
        let of = match &self.output_feedback {
            Some(DesignRecord {
                ac: Some(ac),
                bc: Some(bc),
                cc: Some(cc),
                dc: Some(dc),
                ..
            }) => Some(Controller::OutputFeedback {
                ac: matrix(ac, "Ac", path)?,
                bc: matrix(bc, "Bc", path)?,
                cc: matrix(cc, "Cc", path)?,
                dc: matrix(dc, "Dc", path)?,
            }),
            _ => None,
        };
        Ok((sf, of))
    }

    /// The robust state feedback of the record, if it has one: u = K x, or the dynamic state
    /// feedback of its filters.
    pub fn robust_controller(&self, path: &Path) -> Result<Option<Controller>, RecordError> {
        Ok(match &self.robust_state_feedback {
            Some(DesignRecord { k: Some(k), .. }) => Some(Controller::StateFeedback {
                k: matrix(k, "K", path)?,
            }),
            Some(DesignRecord {
                ac: Some(ac),
                bc: Some(bc),
                cc: Some(cc),
                dc: Some(dc),
                ..
            }) => Some(Controller::DynamicStateFeedback {
                ac: matrix(ac, "Ac", path)?,
                bc: matrix(bc, "Bc", path)?,
                cc: matrix(cc, "Cc", path)?,
                dc: matrix(dc, "Dc", path)?,
            }),
            _ => None,
        })
    }

    /// Why each design that failed failed, named.
    pub fn failures(&self) -> Vec<String> {
        let mut failed = Vec::new();
        if let Some(e) = &self.state_feedback.error {
            failed.push(format!("state feedback: {e}"));
        }
        if let Some(DesignRecord { error: Some(e), .. }) = &self.output_feedback {
            failed.push(format!("output feedback: {e}"));
        }
        if let Some(DesignRecord { error: Some(e), .. }) = &self.robust_state_feedback {
            failed.push(format!("robust state feedback: {e}"));
        }
        failed
    }
}

impl DesignRecord {
    /// The matrices the record holds, by their key.
    fn matrices(&self) -> impl Iterator<Item = (&'static str, &Vec<Vec<f64>>)> {
        [
            ("K", &self.k),
            ("Ac", &self.ac),
            ("Bc", &self.bc),
            ("Cc", &self.cc),
            ("Dc", &self.dc),
        ]
        .into_iter()
        .filter_map(|(key, rows)| rows.as_ref().map(|rows| (key, rows)))
    }

    fn failed(error: Option<String>) -> DesignRecord {
        DesignRecord {
            method: None,
            gamma: None,
            gamma_optimal: None,
            verified_hinf: None,
            error,
            k: None,
            ac: None,
            bc: None,
            cc: None,
            dc: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_round_trips_bit_for_bit() {
        let k = vec![
            vec![-8757.591234567891, 1e-300, 3.0],
            vec![0.1, -0.2, 1.0 / 3.0],
        ];
        let designs = Designs {
            spec_digest: digest(b"spec"),
            operating_point: Some("loaded".into()),
            state_feedback: DesignRecord {
                method: Some("Riccati".into()),
                gamma: Some(1.0 / 7.0),
                k: Some(k.clone()),
                ..DesignRecord::failed(None)
            },
            output_feedback: Some(DesignRecord::failed(Some("why \"quoted\"\nnext".into()))),
            robust_state_feedback: Some(DesignRecord {
                ac: Some(vec![vec![-300.0]]),
                bc: Some(vec![vec![0.5, -1e-7, 2.0, 1.0 / 9.0]]),
                cc: Some(vec![vec![1.0]]),
                dc: Some(vec![vec![0.0; 4]]),
                ..DesignRecord::failed(None)
            }),
        };
        let text = designs.to_text("# @generated by ridegen from x.toml (model m)");
        let back = Designs::parse(&text, Path::new("m.toml")).unwrap();
        assert_eq!(back, designs);
        let (sf, of) = back.controllers(Path::new("m.toml")).unwrap();
        let Some(Controller::StateFeedback { k: km }) = sf else {
            panic!("state feedback");
        };
        assert_eq!(km[(0, 0)].to_bits(), k[0][0].to_bits());
        assert!(of.is_none());
        let Some(Controller::DynamicStateFeedback { bc, .. }) =
            back.robust_controller(Path::new("m.toml")).unwrap()
        else {
            panic!("dynamic robust state feedback");
        };
        assert_eq!(bc[(0, 3)].to_bits(), (1.0f64 / 9.0).to_bits());
        assert_eq!(back.failures().len(), 1);
        assert!(Designs::parse("spec_digest = \"x\"", Path::new("m.toml")).is_err());
    }

    #[test]
    fn the_digest_tells_texts_apart() {
        assert_eq!(digest(b""), "cbf29ce484222325");
        assert_ne!(digest(b"k = 1"), digest(b"k = 2"));
    }
}
