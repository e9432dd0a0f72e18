//! `build`'s manifest `DIR/ridegen-build.json`: `{ "spec", "status" ("running", "complete",
//! "failed"), "files", "stale", "error" (only when failed) }`, `files` and `stale` relative
//! to DIR, `files` in the order written.

use serde_json::{Value, json};

/// The manifest of a build.
pub fn manifest_json(
    spec: &str,
    status: &str,
    files: &[String],
    stale: &[String],
    error: Option<&str>,
) -> Value {
    let mut manifest = json!({
        "spec": spec,
        "status": status,
        "files": files,
        "stale": stale,
    });
    if let Some(error) = error {
        manifest["error"] = error.into();
    }
    manifest
}

/// The files an earlier manifest lists (its `files` and `stale`), none if `text` is not a
/// manifest.
pub(crate) fn manifest_files(text: &str) -> Vec<String> {
    let Ok(manifest) = serde_json::from_str::<Value>(text) else {
        return Vec::new();
    };
    ["files", "stale"]
        .iter()
        .filter_map(|key| manifest[key].as_array())
        .flatten()
        .filter_map(|f| f.as_str().map(str::to_string))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What one build writes, the next reads back.
    #[test]
    fn a_manifest_lists_its_files_and_stale_ones() {
        let files = ["model.json".to_string(), "code/c/car.h".to_string()];
        let stale = ["synth_paper.json".to_string()];
        let manifest = manifest_json("car.toml", "failed", &files, &stale, Some("why"));
        assert_eq!(
            manifest.to_string(),
            r#"{"spec":"car.toml","status":"failed","files":["model.json","code/c/car.h"],"stale":["synth_paper.json"],"error":"why"}"#
        );
        assert_eq!(
            manifest_files(&manifest.to_string()),
            ["model.json", "code/c/car.h", "synth_paper.json"]
        );
        assert!(manifest_files("not json").is_empty());
    }
}
