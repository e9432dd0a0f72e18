//! The audit's document: `audit --json` and `build`'s `audit.json`, `{ "source", "equations":
//! [ { "label", "coordinate", "status", "factor", "difference", "difference_terms",
//! "difference_expanded", "published", "derived" } ] }`.

use crate::audit::Audit;
use crate::expr::Text;
use serde_json::{Value, json};

/// The JSON document of an audit.
pub fn audit_json(audit: &Audit) -> Value {
    let print = |e: &crate::expr::Expr| crate::expr::print(e, &audit.table, &Text);
    let equations: Vec<Value> = audit
        .equations
        .iter()
        .map(|e| {
            json!({
                "label": e.label,
                "coordinate": e.coordinate,
                "status": e.status.as_str(),
                "factor": e.factor.as_ref().map(print),
                "difference": print(&e.difference),
                "difference_terms": e.difference.terms().iter().map(|(c, t)| print(&t.scale(*c))).collect::<Vec<_>>(),
                "difference_expanded": print(&e.difference_expanded),
                "published": e.published,
                "derived": e.derived,
            })
        })
        .collect();
    json!({ "source": audit.title, "equations": equations })
}
