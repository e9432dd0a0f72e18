//! Rendering: the Tera templates of `templates/` (compiled into the binary, so the output
//! does not depend on the working directory) applied to a [`Context`], and the normalisation
//! that makes the output byte-for-byte stable.

use super::context::{Context, Language};
use super::{CodegenError, GeneratedFile};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The templates, by name (the path under `templates/`).
const TEMPLATES: &[(&str, &str)] = &[
    (
        "c/macros.tera",
        include_str!("../../templates/c/macros.tera"),
    ),
    ("c/header.h", include_str!("../../templates/c/header.h")),
    ("c/source.c", include_str!("../../templates/c/source.c")),
    (
        "rust/macros.tera",
        include_str!("../../templates/rust/macros.tera"),
    ),
    (
        "rust/module.rs",
        include_str!("../../templates/rust/module.rs"),
    ),
    (
        "matlab/macros.tera",
        include_str!("../../templates/matlab/macros.tera"),
    ),
    (
        "matlab/default_params.m",
        include_str!("../../templates/matlab/default_params.m"),
    ),
    (
        "matlab/state_space.m",
        include_str!("../../templates/matlab/state_space.m"),
    ),
    (
        "matlab/output_matrices.m",
        include_str!("../../templates/matlab/output_matrices.m"),
    ),
    (
        "matlab/dynamics.m",
        include_str!("../../templates/matlab/dynamics.m"),
    ),
    (
        "matlab/nonlinear_dynamics.m",
        include_str!("../../templates/matlab/nonlinear_dynamics.m"),
    ),
    (
        "matlab/model_init.m",
        include_str!("../../templates/matlab/model_init.m"),
    ),
    (
        "matlab/check_equilibrium.m",
        include_str!("../../templates/matlab/check_equilibrium.m"),
    ),
    (
        "matlab/equilibrium.m",
        include_str!("../../templates/matlab/equilibrium.m"),
    ),
    (
        "matlab/sf_control.m",
        include_str!("../../templates/matlab/sf_control.m"),
    ),
    (
        "matlab/sf_rk4_step.m",
        include_str!("../../templates/matlab/sf_rk4_step.m"),
    ),
    (
        "matlab/of_reset.m",
        include_str!("../../templates/matlab/of_reset.m"),
    ),
    (
        "matlab/of_step.m",
        include_str!("../../templates/matlab/of_step.m"),
    ),
    (
        "matlab/of_continuous.m",
        include_str!("../../templates/matlab/of_continuous.m"),
    ),
    (
        "matlab/of_rk4_step.m",
        include_str!("../../templates/matlab/of_rk4_step.m"),
    ),
    (
        "matlab/rsf_control.m",
        include_str!("../../templates/matlab/rsf_control.m"),
    ),
    (
        "matlab/rsf_rk4_step.m",
        include_str!("../../templates/matlab/rsf_rk4_step.m"),
    ),
    (
        "matlab/rsf_continuous.m",
        include_str!("../../templates/matlab/rsf_continuous.m"),
    ),
    (
        "matlab/rsf_reset.m",
        include_str!("../../templates/matlab/rsf_reset.m"),
    ),
    (
        "matlab/rsf_step.m",
        include_str!("../../templates/matlab/rsf_step.m"),
    ),
];

fn tera() -> Result<&'static tera::Tera, CodegenError> {
    static TERA: OnceLock<Result<tera::Tera, String>> = OnceLock::new();
    engine(&TERA, TEMPLATES, "templates/")
}

/// A Tera engine holding `templates` (name, text), built once into `cell`, with autoescape
/// off (each target escapes in its own way, in the context); a template that does not parse
/// is an error naming `folder`.
pub(crate) fn engine(
    cell: &'static OnceLock<Result<tera::Tera, String>>,
    templates: &[(&'static str, &'static str)],
    folder: &str,
) -> Result<&'static tera::Tera, CodegenError> {
    cell.get_or_init(|| {
        let mut tera = tera::Tera::default();
        tera.autoescape_on(Vec::new());
        tera.add_raw_templates(templates.iter().copied())
            .map_err(|e| error_chain(&e))?;
        Ok(tera)
    })
    .as_ref()
    .map_err(|message| CodegenError::Template {
        template: folder.into(),
        message: message.clone(),
    })
}

/// Tera's error with its causes (the useful part is often in a cause).
pub(crate) fn error_chain(e: &tera::Error) -> String {
    let mut message = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(cause) = source {
        message.push_str(": ");
        message.push_str(&cause.to_string());
        source = cause.source();
    }
    message
}

/// Trailing blanks removed, runs of blank lines collapsed to one, one final newline.
pub(crate) fn normalise(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut blank_run = 0;
    for line in text.lines() {
        let line = line.trim_end();
        if line.is_empty() {
            blank_run += 1;
            if blank_run > 1 || out.is_empty() {
                continue;
            }
        } else {
            blank_run = 0;
        }
        out.push_str(line);
        out.push('\n');
    }
    while out.ends_with("\n\n") {
        out.pop();
    }
    out
}

/// The files of one language: `(template, file name)` pairs rendered with the context.
pub(crate) fn render(
    language: Language,
    context: &Context,
) -> Result<Vec<GeneratedFile>, CodegenError> {
    let tera = tera()?;
    let name = &context.name;
    let mut jobs: Vec<(&str, String)> = Vec::new();
    match language {
        Language::C => {
            jobs.push(("c/header.h", format!("{name}.h")));
            jobs.push(("c/source.c", format!("{name}.c")));
        }
        Language::Rust => jobs.push(("rust/module.rs", format!("{name}.rs"))),
        Language::Matlab => {
            let mut functions = vec![
                "default_params",
                "state_space",
                "output_matrices",
                "dynamics",
                "model_init",
            ];
            if context.nonlinear.is_some() {
                functions.push("nonlinear_dynamics");
            }
            if context.equilibrium_check.is_some() {
                functions.push("check_equilibrium");
            }
            if context.equilibrium_solve.is_some() {
                functions.push("equilibrium");
            }
            if context.state_feedback.is_some() {
                functions.extend(["sf_control", "sf_rk4_step"]);
            }
            if context.output_feedback.is_some() {
                functions.extend(["of_reset", "of_step", "of_continuous", "of_rk4_step"]);
            }
            match &context.robust {
                Some(r) if r.order == 0 => functions.extend(["rsf_control", "rsf_rk4_step"]),
                Some(_) => {
                    functions.extend(["rsf_reset", "rsf_step", "rsf_continuous", "rsf_rk4_step"])
                }
                None => {}
            }
            for f in functions {
                let template = TEMPLATES
                    .iter()
                    .map(|(t, _)| *t)
                    .find(|t| t.strip_prefix("matlab/") == Some(&format!("{f}.m")))
                    .ok_or_else(|| CodegenError::Template {
                        template: format!("matlab/{f}.m"),
                        message: "missing".into(),
                    })?;
                jobs.push((template, format!("{name}_{f}.m")));
            }
        }
    }
    let tera_context =
        tera::Context::from_serialize(context).map_err(|e| CodegenError::Template {
            template: "context".into(),
            message: error_chain(&e),
        })?;
    jobs.into_iter()
        .map(|(template, file)| {
            let text =
                tera.render(template, &tera_context)
                    .map_err(|e| CodegenError::Template {
                        template: template.to_string(),
                        message: error_chain(&e),
                    })?;
            Ok(GeneratedFile::sealed(
                PathBuf::from(language.folder()).join(file),
                normalise(&text),
            ))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalisation() {
        assert_eq!(normalise("\n\na  \n\n\n\nb\t\n\n"), "a\n\nb\n");
        assert_eq!(normalise("x"), "x\n");
    }
}
