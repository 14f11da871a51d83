//! The original SARSOP's `.policy` file: the lower-bound α-vectors as XML.
//!
//! The APPL toolkit (`pomdpsol`, `pomdpsim`, `pomdpeval`) reads policies of
//! this shape, so a policy we write can be simulated by the original tools
//! on the `.pomdp` it was computed for (the states must be the same, in the
//! same order):
//!
//! ```text
//! <?xml version="1.0" encoding="ISO-8859-1"?>
//! <Policy version="0.1" type="value" model="…" xmlns:xsi="…" xsi:noNamespaceSchemaLocation="policyx.xsd">
//! <AlphaVector vectorLength="|S|" numObsValue="1" numVectors="N">
//! <Vector action="a" obsValue="0">v0 v1 … </Vector>
//! …
//! </AlphaVector>
//! </Policy>
//! ```
//!
//! Actions are 0-based. Values are printed with Rust's shortest round-trip
//! formatting, so reading the file back gives the same doubles. Writing is a
//! pure function to a `String`; files are the front end's business.

use std::fmt::Write;

use super::alpha::AlphaPolicy;

/// The policy in the original SARSOP's XML format, with `model` in the
/// header's `model` attribute (XML-escaped).
pub fn write_with_model(policy: &AlphaPolicy, model: &str) -> String {
    let n = policy.vectors.first().map_or(0, |v| v.values.len());
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n\n");
    let _ = writeln!(
        out,
        "<Policy version=\"0.1\" type=\"value\" model=\"{}\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" xsi:noNamespaceSchemaLocation=\"policyx.xsd\">",
        escape(model)
    );
    let _ = writeln!(
        out,
        "<AlphaVector vectorLength=\"{n}\" numObsValue=\"1\" numVectors=\"{}\">",
        policy.vectors.len()
    );
    for v in &policy.vectors {
        let _ = write!(out, "<Vector action=\"{}\" obsValue=\"0\">", v.action);
        for x in &v.values {
            let _ = write!(out, "{} ", format_value(*x));
        }
        out.push_str("</Vector>\n");
    }
    out.push_str("</AlphaVector> </Policy>\n");
    out
}

/// The policy in the original SARSOP's XML format (model name `pomcheck`).
pub fn write(policy: &AlphaPolicy) -> String {
    write_with_model(policy, "pomcheck")
}

/// Shortest round-trip text; integers keep no exponent, and the original's
/// parser (which misreads `.5`) always sees a leading digit.
fn format_value(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        format!("{x:?}")
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::AlphaVector;

    #[test]
    fn writes_the_original_shape() {
        let p = AlphaPolicy {
            vectors: vec![
                AlphaVector {
                    action: 0,
                    values: vec![1.5, -0.25],
                },
                AlphaVector {
                    action: 2,
                    values: vec![0.0, 1e-20],
                },
            ],
            successors: Vec::new(),
        };
        let x = write_with_model(&p, "a<b");
        assert!(x.starts_with("<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>"));
        assert!(x.contains("model=\"a&lt;b\""));
        assert!(x.contains("<AlphaVector vectorLength=\"2\" numObsValue=\"1\" numVectors=\"2\">"));
        assert!(x.contains("<Vector action=\"0\" obsValue=\"0\">1.5 -0.25 </Vector>"));
        assert!(x.contains("<Vector action=\"2\" obsValue=\"0\">0 1e-20 </Vector>"));
        assert!(x.trim_end().ends_with("</AlphaVector> </Policy>"));
        // Values read back exactly.
        let line = x.lines().find(|l| l.contains("action=\"0\"")).unwrap();
        let body = line.split('>').nth(1).unwrap().split('<').next().unwrap();
        let back: Vec<f64> = body
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(back, vec![1.5, -0.25]);
    }
}
