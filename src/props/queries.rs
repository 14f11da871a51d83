//! From a property file (or a formula typed by hand) to the formulas a front end checks.
//!
//! **Where it fits.** The one place where `.props` text meets a loaded model: `pomcheck check
//! --props` (through `cli::common::PropsArgs`), `pomcheck bench` and the web worker all call
//! [`queries_with`] or [`queries`] (or [`formula_query`] for a formula given directly), so they
//! cannot disagree on which formula a property means, which labels it adds, or when
//! `G !"__disabled"` is conjoined. Reading files stays with the callers; this module sees text.
//!
//! **Two entry points.** [`queries_with`] reads the whole file — its `const`, `formula` and
//! `label` declarations, constants given by the caller, `Pmin` (as `1 − Pmax(¬φ)`, flagged by
//! [`Query::negated`]) — and reports the properties it refuses (reward properties, bounds)
//! beside the ones it checks; `check --props`, `bench`, `evaluate` and the page all use it.
//! [`queries`], the earlier interface, is kept for library callers that report `Pmax` only: it
//! refuses `Pmin` and fails on any refused property.
//!
//! **Errors** carry the property's line in the file and its column in that line, so a front end
//! can put a caret under it.
//!
//! **Cost.** That of [`super::parse_property_in`] per property, plus one pass over the states per
//! expression label it adds.

use super::{avoid_disabled, parse_items, Context, Item, ModelView, PropsError, PropsErrorKind};
use crate::model::prism::{PrismModel, Scope};
use crate::model::Pomdp;

/// A formula to check, ready for the LTL parser.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Query {
    /// The property's `"name"`, else its 1-based index in the file; `formula` for a formula
    /// given directly.
    pub name: String,
    /// Spot-syntax LTL over the model's labels (with `G !"__disabled"` when the model has the
    /// sink for disabled actions). For `Pmin=? [ φ ]` it is `¬φ`: see [`Query::negated`].
    pub ltl: String,
    /// The property's line in its file, from 1 (`None` for a formula given directly).
    pub line: Option<usize>,
    /// `true` for `Pmin=? [ φ ]`: the front end checks `Pmax(ltl)` and reports
    /// `Pmin(φ) = 1 − Pmax(¬φ)`, bounds through [`super::flip_bounds`].
    pub negated: bool,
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

/// Options of [`queries_with`].
#[derive(Clone, Copy, Debug, Default)]
pub struct QueryOptions<'a> {
    /// One property by name or 1-based index; `None` takes all.
    pub property: Option<&'a str>,
    /// Values of the file's undefined constants (`(name, value)`, as the CLI's `--const`).
    pub constants: &'a [(String, String)],
}

/// A property the file has but Pomcheck does not compute.
#[derive(Clone, Debug, PartialEq)]
pub struct Refused {
    /// Its name, else its 1-based index.
    pub name: String,
    /// Why (with its line and column).
    pub error: PropsError,
}

/// The properties of a file: those to check and those refused.
#[derive(Clone, Debug, PartialEq)]
pub struct QuerySet {
    /// The formulas to check, in file order.
    pub queries: Vec<Query>,
    /// The properties refused (reward properties, bounds…), in file order.
    pub refused: Vec<Refused>,
}

/// The formula `ltl` given directly (Spot syntax), with `G !"__disabled"` conjoined when the
/// model has the sink for disabled actions (see [`avoid_disabled`]).
pub fn formula_query(ltl: &str, pomdp: &Pomdp) -> Query {
    Query {
        name: "formula".to_string(),
        ltl: avoid_disabled(ltl, pomdp),
        line: None,
        negated: false,
    }
}

/// The properties of the `.props` text `props_text` as formulas over `pomdp`, whose labels gain
/// what the properties need (expression labels such as `"s=3"`, the built-ins `"init"` and
/// `"deadlock"`, the file's `label`s). `scope` is the PRISM program's (its constants, formulas and
/// Boolean variables; `None` for other models). A property selected by `options.property` that
/// is refused is an error; so is a selection with nothing to check.
pub fn queries_with(
    props_text: &str,
    pomdp: &mut Pomdp,
    vars: Variables<'_>,
    scope: Option<&Scope>,
    options: &QueryOptions<'_>,
) -> Result<QuerySet, PropsError> {
    let items = parse_items(props_text, 0)?;
    let mut out = QuerySet {
        queries: Vec::new(),
        refused: Vec::new(),
    };
    let mut labels: Vec<(String, Vec<u32>)> = Vec::new();
    {
        let view = ModelView {
            pomdp,
            variables: vars.names,
            valuations: vars.valuations,
            deadlocks: vars.deadlocks,
            scope,
        };
        let mut ctx = Context::new(&view, options.constants);
        let mut index = 0;
        for item in &items {
            let Item::Property(p) = item else {
                ctx.declare(item)?;
                continue;
            };
            index += 1;
            let index_name = index.to_string();
            let name = match p {
                Ok(d) => d.name.clone(),
                Err((n, _, _)) => n.clone(),
            }
            .unwrap_or_else(|| index_name.clone());
            if options
                .property
                .is_some_and(|want| want != name && want != index_name)
            {
                continue;
            }
            match p {
                Err((_, _, e)) => {
                    if options.property.is_some() {
                        return Err(e.clone());
                    }
                    out.refused.push(Refused {
                        name,
                        error: e.clone(),
                    });
                }
                Ok(d) => {
                    let prop = ctx.property(d)?;
                    for l in prop.extra_labels {
                        if !labels.iter().any(|(n, _)| *n == l.0) {
                            labels.push(l);
                        }
                    }
                    out.queries.push(Query {
                        name,
                        ltl: prop.ltl,
                        line: Some(d.line),
                        negated: prop.negated,
                    });
                }
            }
        }
    }
    for (name, states) in labels {
        pomdp.labels.state.entry(name).or_insert(states);
    }
    if out.queries.is_empty() {
        if let Some(r) = out.refused.first() {
            return Err(r.error.clone());
        }
        return Err(PropsError {
            line: 1,
            column: 1,
            kind: PropsErrorKind::NoProperty(match options.property {
                Some(want) => format!("no property is named or numbered `{want}`"),
                None => "the file has no property".to_string(),
            }),
        });
    }
    Ok(out)
}

/// [`queries_with`] for front ends that report `Pmax` only: a `Pmin` property, or any refused
/// one, is an error; no constants, no program scope.
pub fn queries(
    props_text: &str,
    pomdp: &mut Pomdp,
    vars: Variables<'_>,
    property: Option<&str>,
) -> Result<Vec<Query>, PropsError> {
    let options = QueryOptions {
        property,
        constants: &[],
    };
    let mut scratch = pomdp.clone();
    let set = queries_with(props_text, &mut scratch, vars, None, &options)?;
    if let Some(r) = set.refused.first() {
        return Err(r.error.clone());
    }
    if let Some(q) = set.queries.iter().find(|q| q.negated) {
        return Err(PropsError {
            line: q.line.unwrap_or(1),
            column: 1,
            kind: PropsErrorKind::NotSupported(
                "Pmin here (it is checked as 1 − Pmax(¬φ), which this front end does not report yet)"
                    .into(),
            ),
        });
    }
    *pomdp = scratch;
    Ok(set.queries)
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
    fn whole_files_with_declarations_pmin_and_refused_properties() {
        let m = prism::parse(MODEL).unwrap();
        let mut pomdp = m.pomdp.clone();
        let text = "const int T;\nformula last = s=T;\nlabel \"end\" = last & \"goal\";\n\
                    Rmin=? [ F \"goal\" ];\n\"lo\": Pmin=? [ F \"end\" ];\nPmax=? [ X last ];\n";
        let given = vec![("T".to_string(), "1".to_string())];
        let options = QueryOptions {
            property: None,
            constants: &given,
        };
        let set = queries_with(
            text,
            &mut pomdp,
            Variables::of_prism(&m),
            Some(&m.scope),
            &options,
        )
        .unwrap();
        assert_eq!(set.refused.len(), 1);
        assert_eq!(set.refused[0].name, "1");
        assert_eq!(set.refused[0].error.line, 4);
        assert!(set.refused[0].error.to_string().contains("reward"));
        assert_eq!(set.queries.len(), 2);
        let lo = &set.queries[0];
        assert!(lo.negated);
        assert_eq!(lo.ltl, format!("(!(F(\"end\"))) & G !\"{DISABLED_LABEL}\""));
        assert_eq!(pomdp.labels.state["end"], pomdp.labels.state["goal"]);
        assert_eq!(set.queries[1].name, "3");
        assert_eq!(pomdp.labels.state["last"], pomdp.labels.state["goal"]);
        // Without T the file's constant is named with --const.
        let e = queries_with(
            text,
            &mut pomdp,
            Variables::of_prism(&m),
            Some(&m.scope),
            &QueryOptions::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("--const T="), "{e}");
        // The earlier interface refuses Pmin and refused properties.
        assert!(queries(text, &mut pomdp, Variables::of_prism(&m), None).is_err());
        // Selecting the refused property is its error.
        let options = QueryOptions {
            property: Some("1"),
            constants: &given,
        };
        let e = queries_with(
            text,
            &mut pomdp,
            Variables::of_prism(&m),
            Some(&m.scope),
            &options,
        )
        .unwrap_err();
        assert!(matches!(e.kind, PropsErrorKind::NotSupported(_)), "{e}");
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
