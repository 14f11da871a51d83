//! From a property file (or a formula typed by hand) to the formulas a front end checks.
//!
//! **Where it fits.** The one place where `.props` text meets a loaded model: `pomcheck check
//! --props` (through `cli::common::PropsArgs`), `pomcheck bench` and the web worker all call
//! [`queries`] (or [`formula_query`] for a formula given directly), so they cannot disagree on
//! which formula a property means, which labels it adds, or when `G !"__disabled"` is conjoined.
//! Reading files stays with the callers; this module sees text.
//!
//! **Errors** carry the property's line in the file and its column in that line (the `"name":`
//! prefix and leading blanks counted), so a front end can put a caret under it.
//!
//! **Cost.** That of [`super::parse_property_in`] per property, plus one pass over the states per
//! comparison label it adds.

use super::{
    avoid_disabled, parse_property_in, parse_props_file, ModelView, PropsError, PropsErrorKind,
};
use crate::model::prism::PrismModel;
use crate::model::Pomdp;

/// A formula to check, ready for the LTL parser.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Query {
    /// The property's `"name"`, else its 1-based index in the file; `formula` for a formula
    /// given directly.
    pub name: String,
    /// Spot-syntax LTL over the model's labels (with `G !"__disabled"` when the model has the
    /// sink for disabled actions).
    pub ltl: String,
    /// The property's line in its file, from 1 (`None` for a formula given directly).
    pub line: Option<usize>,
}

/// What a PRISM or DRN model adds to its POMDP for properties: variables, their values per
/// state, and the states without enabled actions. Empty for `.pomdp` and JSON models.
#[derive(Clone, Copy, Debug, Default)]
pub struct Variables<'a> {
    /// Variable names, in declaration order.
    pub names: &'a [String],
    /// Per state, the value of each variable (empty for states without values, as the sink).
    pub valuations: &'a [Vec<i64>],
    /// States without enabled actions, for the built-in `"deadlock"`.
    pub deadlocks: &'a [u32],
}

impl<'a> Variables<'a> {
    /// The variables of a model read from a PRISM or DRN file.
    pub fn of_prism(m: &'a PrismModel) -> Variables<'a> {
        Variables {
            names: &m.variables,
            valuations: &m.valuations,
            deadlocks: &m.deadlocks,
        }
    }
}

/// The formula `ltl` given directly (Spot syntax), with `G !"__disabled"` conjoined when the
/// model has the sink for disabled actions (see [`avoid_disabled`]).
pub fn formula_query(ltl: &str, pomdp: &Pomdp) -> Query {
    Query {
        name: "formula".to_string(),
        ltl: avoid_disabled(ltl, pomdp),
        line: None,
    }
}

/// The properties of the `.props` text `props_text` as formulas over `pomdp`, whose labels gain
/// what the properties need (comparisons such as `"s=3"`, the built-ins `"init"` and
/// `"deadlock"`). `property` selects one by name or 1-based index; `None` takes all. An empty
/// selection is an error.
pub fn queries(
    props_text: &str,
    pomdp: &mut Pomdp,
    vars: Variables<'_>,
    property: Option<&str>,
) -> Result<Vec<Query>, PropsError> {
    let entries = parse_props_file(props_text)?;
    let lines: Vec<&str> = props_text.lines().collect();
    let mut out = Vec::new();
    for (k, e) in entries.iter().enumerate() {
        let index = (k + 1).to_string();
        let name = e.name.clone().unwrap_or_else(|| index.clone());
        if property.is_some_and(|want| want != name && want != index) {
            continue;
        }
        // The whole line (without its comment), so columns count from the line's start.
        let raw = lines.get(e.line - 1).copied().unwrap_or(e.text.as_str());
        let raw = raw.find("//").map_or(raw, |c| &raw[..c]);
        let view = ModelView {
            pomdp,
            variables: vars.names,
            valuations: vars.valuations,
            deadlocks: vars.deadlocks,
        };
        let p = parse_property_in(raw, &view).map_err(|err| PropsError {
            line: err.line + e.line - 1,
            ..err
        })?;
        p.apply_labels(pomdp);
        out.push(Query {
            name,
            ltl: p.ltl,
            line: Some(e.line),
        });
    }
    if out.is_empty() {
        return Err(PropsError {
            line: 1,
            column: 1,
            kind: PropsErrorKind::NoProperty(match property {
                Some(want) => format!("no property is named or numbered `{want}`"),
                None => "the file has no property".to_string(),
            }),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::prism;
    use crate::props::DISABLED_LABEL;

    /// A two-state chain where `b` is disabled in state 1 (so the sink exists).
    const MODEL: &str = "pomdp\nobservables o endobservables\nmodule m\n  s : [0..1] init 0;\n  o : [0..1] init 0;\n  [a] s=0 -> (s'=1) & (o'=1);\n  [b] s=0 -> (s'=0);\n  [a] s=1 -> (s'=1);\nendmodule\nlabel \"goal\" = s=1;\n";

    #[test]
    fn properties_become_formulas_with_labels_and_the_sink_avoided() {
        let m = prism::parse(MODEL).unwrap();
        assert!(m.sink.is_some());
        let mut pomdp = m.pomdp.clone();
        let text = "// two properties\n\"reach\": Pmax=? [ F \"goal\" ]\nPmax=? [ s=0 U s=1 ] // a comparison\n";
        let qs = queries(text, &mut pomdp, Variables::of_prism(&m), None).unwrap();
        assert_eq!(qs.len(), 2);
        assert_eq!((qs[0].name.as_str(), qs[0].line), ("reach", Some(2)));
        assert_eq!((qs[1].name.as_str(), qs[1].line), ("2", Some(3)));
        assert!(qs
            .iter()
            .all(|q| q.ltl.ends_with(&format!("G !\"{DISABLED_LABEL}\""))));
        assert!(pomdp.labels.state.contains_key("s=1"), "{:?}", pomdp.labels);
        // Selection by name or index; the formula path conjoins the sink once.
        let one = queries(text, &mut pomdp, Variables::of_prism(&m), Some("2")).unwrap();
        assert_eq!(one, qs[1..]);
        let f = formula_query("F goal", &pomdp);
        assert_eq!(f.ltl, format!("(F goal) & G !\"{DISABLED_LABEL}\""));
        assert_eq!(formula_query(&f.ltl, &pomdp).ltl, f.ltl);
    }

    #[test]
    fn errors_point_into_the_file() {
        let m = prism::parse(MODEL).unwrap();
        let mut pomdp = m.pomdp.clone();
        let vars = Variables::of_prism(&m);
        // Line 3, after a name prefix: the column counts from the line's start.
        let e = queries(
            "\n\n  \"p\": Pmax=? [ F \"nowhere\" ]\n",
            &mut pomdp,
            vars,
            None,
        )
        .unwrap_err();
        assert_eq!((e.line, e.column), (3, 19), "{e}");
        assert!(matches!(e.kind, PropsErrorKind::UnknownLabel(_)), "{e}");
        let e = queries("Pmin=? [ F \"goal\" ]\n", &mut pomdp, vars, None).unwrap_err();
        assert!(matches!(e.kind, PropsErrorKind::NotSupported(_)), "{e}");
        let e = queries("// nothing\n", &mut pomdp, vars, None).unwrap_err();
        assert!(matches!(e.kind, PropsErrorKind::NoProperty(_)), "{e}");
        let e = queries("Pmax=? [ F \"goal\" ]\n", &mut pomdp, vars, Some("x")).unwrap_err();
        assert!(e.to_string().contains("`x`"), "{e}");
    }
}
