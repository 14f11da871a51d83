//! PRISM-style properties become Spot-syntax LTL text plus the labels their
//! comparisons need.

use pomcheck::model::prism::{self, PrismModel};
use pomcheck::props::{self, ModelView, PropsErrorKind};

fn model(name: &str) -> PrismModel {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prism/").to_string() + name;
    prism::parse(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn names(m: &PrismModel, states: &[u32]) -> Vec<String> {
    let mut v: Vec<String> = states
        .iter()
        .map(|&s| m.pomdp.states[s as usize].clone())
        .collect();
    v.sort();
    v
}

#[test]
fn labels_and_the_disabled_sink() {
    let m = model("tiger.prism");
    let p = props::parse_property("Pmax=? [ F \"won\" ]", &m).unwrap();
    assert_eq!(p.ltl, "(F(\"won\")) & G !\"__disabled\"");
    assert!(p.extra_labels.is_empty());
    assert_eq!(p.name, None);
    // The grid has no sink: the formula is left alone.
    let g = model("grid.prism");
    let p = props::parse_property("\"safe\": Pmax=? [ !\"trap\" U \"goal\" ]", &g).unwrap();
    assert_eq!(p.ltl, "(!(\"trap\")) U (\"goal\")");
    assert_eq!(p.name.as_deref(), Some("safe"));
}

#[test]
fn expressions_become_labels() {
    let m = model("grid.prism");
    // Explicit parentheses: two temporal operands of `&`.
    let p = props::parse_property("Pmax=? [ (G s!=4) & (F (o>=2 & 7<=s)) ]", &m).unwrap();
    assert_eq!(p.ltl, "(G(\"s!=4\")) & (F(\"o>=2&7<=s\"))");
    let get = |p: &props::Property, n: &str| {
        p.extra_labels
            .iter()
            .find(|(x, _)| x == n)
            .unwrap_or_else(|| panic!("no label {n} in {:?}", p.extra_labels))
            .1
            .clone()
    };
    assert_eq!(names(&m, &get(&p, "s!=4")).len(), 8);
    // One label per maximal expression: `o>=2 & 7<=s` is one atom.
    assert_eq!(names(&m, &get(&p, "o>=2&7<=s")), vec!["s=7,o=2", "s=8,o=2"]);
    // A variable against a variable; the same expression twice gives one label.
    let p = props::parse_property("Pmax=? [ F s=o | X s=o ]", &m).unwrap();
    assert_eq!(p.ltl, "F((\"s=o\") | (X(\"s=o\")))");
    assert_eq!(p.extra_labels.len(), 1);
    assert_eq!(names(&m, &p.extra_labels[0].1), vec!["s=0,o=0"]);
    // Functions, arithmetic and `? :` in atoms.
    let p =
        props::parse_property("Pmax=? [ F min(s, 9) = 2*4 & (o>1 ? true : false) ]", &m).unwrap();
    assert_eq!(
        names(&m, &get(&p, "min(s,9)=2*4&(o>1?true:false)")),
        vec!["s=8,o=2"]
    );
    // On the tiger the sink has no valuation and satisfies no expression.
    let t = model("tiger.prism");
    let p = props::parse_property("Pmax=? [ F o>=0 ]", &t).unwrap();
    assert_eq!(p.extra_labels[0].1.len(), 11);
}

#[test]
fn operators_and_precedence_are_prisms() {
    let m = model("grid.prism");
    // Temporal operators bind looser than every connective (PRISM, Storm).
    let p = props::parse_property("Pmax=? [ !\"trap\" U \"goal\" & F \"corner\" ]", &m).unwrap();
    assert_eq!(p.ltl, "(!(\"trap\")) U ((\"goal\") & (F(\"corner\")))");
    let p = props::parse_property("Pmax=? [ F \"goal\" & \"corner\" ]", &m).unwrap();
    assert_eq!(p.ltl, "F((\"goal\") & (\"corner\"))");
    let p = props::parse_property(
        "Pmax=?[ (\"corner\" => X \"goal\") <=> ((\"trap\" W \"goal\") | (\"goal\" R !\"trap\")) ]",
        &m,
    )
    .unwrap();
    assert_eq!(
        p.ltl,
        "((\"corner\") -> (X(\"goal\"))) <-> (((\"trap\") W (\"goal\")) | ((\"goal\") R (!(\"trap\"))))"
    );
    let p = props::parse_property("Pmax=? [ \"goal\" => \"trap\" => true ]", &m).unwrap();
    assert_eq!(p.ltl, "(\"goal\") -> ((\"trap\") -> (true))");
    // Built-ins.
    let p = props::parse_property("Pmax=? [ \"init\" & F \"deadlock\" ]", &m).unwrap();
    assert_eq!(p.extra_labels[0], ("init".to_string(), vec![0]));
    assert_eq!(names(&m, &p.extra_labels[1].1), vec!["s=4,o=1", "s=8,o=2"]);
}

#[test]
fn pmin_is_the_negation() {
    let m = model("grid.prism");
    let p = props::parse_property("\"lo\": Pmin=? [ !\"trap\" U \"goal\" ];", &m).unwrap();
    assert!(p.negated);
    assert_eq!(p.ltl, "!((!(\"trap\")) U (\"goal\"))");
    let p = props::parse_property("Pmax=? [ F \"goal\" ]", &m).unwrap();
    assert!(!p.negated);
}

#[test]
fn refused_properties() {
    let m = model("grid.prism");
    for (text, what) in [
        ("P=? [ F \"goal\" ]", "P without max"),
        ("P>=0.5 [ F \"goal\" ]", "P without max"),
        ("Pmax>=0.5 [ F \"goal\" ]", "bounds"),
        ("R{\"steps\"}min=? [ F \"goal\" ]", "reward"),
        ("Rmax=? [ F \"goal\" ]", "reward"),
        ("S=? [ \"goal\" ]", "steady-state"),
        ("Pmax=? [ F<=5 \"goal\" ]", "bounded"),
        ("Pmax=? [ \"trap\" U<=3 \"goal\" ]", "bounded"),
        ("filter(max, P=? [ F \"goal\" ], \"init\")", "filters"),
        ("Pmax=? [ F Pmax=? [ F \"goal\" ] ]", "nested"),
    ] {
        let e = props::parse_property(text, &m).unwrap_err();
        assert!(
            matches!(e.kind, PropsErrorKind::NotSupported(_)),
            "{text}: {e}"
        );
        assert!(
            e.to_string().contains("not supported") && e.to_string().contains(what),
            "{text}: {e}"
        );
    }
    let e = props::parse_property("Pmax=? [ F<=5 \"goal\" ]", &m).unwrap_err();
    assert_eq!((e.line, e.column), (1, 11));
}

#[test]
fn bad_properties_point_at_the_problem() {
    let m = model("grid.prism");
    let e = props::parse_property("Pmax=? [ F \"nope\" ]", &m).unwrap_err();
    assert_eq!(e.kind, PropsErrorKind::UnknownLabel("nope".into()));
    assert_eq!(e.column, 12);
    let e = props::parse_property("Pmax=? [ F z=1 ]", &m).unwrap_err();
    assert_eq!(e.kind, PropsErrorKind::UnknownVariable("z".into()));
    assert_eq!(e.column, 12);
    let e = props::parse_property("Pmax=? [ F (\"goal\" ]", &m).unwrap_err();
    assert!(matches!(e.kind, PropsErrorKind::Expected { .. }), "{e}");
    assert_eq!(e.column, 20);
    let e = props::parse_property("Pmax=? [ F \"goal\" ] extra", &m).unwrap_err();
    assert!(matches!(e.kind, PropsErrorKind::Expected { .. }), "{e}");
    // A DRN model has no variables: comparisons are unknown variables.
    let pomdp = &m.pomdp;
    let e = props::parse_property_in("Pmax=? [ F s=8 ]", &ModelView::of_pomdp(pomdp)).unwrap_err();
    assert_eq!(e.kind, PropsErrorKind::UnknownVariable("s".into()));
    let ok =
        props::parse_property_in("Pmax=? [ F \"goal\" ]", &ModelView::of_pomdp(pomdp)).unwrap();
    assert_eq!(ok.ltl, "F(\"goal\")");
}

#[test]
fn props_files() {
    let text =
        "// reachability\n\"reach\": Pmax=? [ F \"goal\" ]\n\n  Pmax=? [ G !\"trap\" ] // safety\n";
    let entries = props::parse_props_file(text).unwrap();
    assert_eq!(entries.len(), 2);
    assert_eq!(entries[0].name.as_deref(), Some("reach"));
    assert_eq!(entries[0].text, "Pmax=? [ F \"goal\" ]");
    assert_eq!(entries[0].line, 2);
    assert_eq!(entries[1].name, None);
    assert_eq!(entries[1].text, "Pmax=? [ G !\"trap\" ]");
    assert_eq!(entries[1].line, 4);
    let m = model("grid.prism");
    for e in &entries {
        props::parse_property(&e.text, &m).unwrap();
    }
    let e = props::parse_props_file("Pmax=? [ F \"goal\" ]\nRmin=? [ F \"goal\" ]\n").unwrap_err();
    assert_eq!((e.line, e.column), (2, 1));
    assert!(matches!(e.kind, PropsErrorKind::NotSupported(_)));
    // Declarations are read; properties may span lines and end with `;`.
    let entries = props::parse_props_file(
        "const int k = 3;\nformula f = s=k;\n\"a\": Pmax=? [ F\n  f ];\nPmin=? [ G !f ]\n",
    )
    .unwrap();
    assert_eq!(entries.len(), 2);
    assert_eq!(
        (entries[0].line, entries[0].text.as_str()),
        (3, "Pmax=? [ F\n  f ]")
    );
    assert_eq!(
        props::property_names("Rmin=? [F \"goal\"]\n\"p\": Pmax=? [F \"goal\"]\n").unwrap(),
        vec![("1".to_string(), 1), ("p".to_string(), 2)]
    );
}

#[test]
fn avoid_disabled_for_plain_ltl() {
    let t = model("tiger.prism");
    assert_eq!(
        props::avoid_disabled("F \"won\"", &t.pomdp),
        "(F \"won\") & G !\"__disabled\""
    );
    let g = model("grid.prism");
    assert_eq!(props::avoid_disabled("F \"goal\"", &g.pomdp), "F \"goal\"");
}

#[test]
fn the_ltl_text_parses_with_the_ltl_parser() {
    let g = model("grid.prism");
    let t = model("tiger.prism");
    for (m, text, atoms) in [
        (&t, "Pmax=? [ F \"won\" ]", vec!["__disabled", "won"]),
        (
            &g,
            "Pmax=? [ G (s!=4) & F (o>=2 & 7<=s) ]",
            vec!["o>=2&7<=s", "s!=4"],
        ),
        (
            &g,
            "Pmax=?[ \"corner\" => X \"goal\" <=> (\"trap\" W \"goal\") | \"goal\" R !\"trap\" ]",
            vec!["corner", "goal", "trap"],
        ),
        (&g, "Pmin=? [ F s=8 ]", vec!["s=8"]),
        (&g, "Pmax=? [ \"init\" & true U false ]", vec!["init"]),
    ] {
        let p = props::parse_property(text, m).unwrap();
        let f = pomcheck::ltl::parse(&p.ltl).unwrap_or_else(|e| panic!("{}: {e:?}", p.ltl));
        let mut got = f.atoms();
        got.sort();
        assert_eq!(got, atoms, "{}", p.ltl);
        // Every atom is a model label or an extra label.
        for a in &got {
            assert!(
                m.pomdp.labels.contains(a) || p.extra_labels.iter().any(|(n, _)| n == a),
                "{a}"
            );
        }
    }
}

fn margs(path: &str) -> pomcheck::cli::common::ModelArgs {
    pomcheck::cli::common::ModelArgs {
        model: path.to_string(),
        labels: None,
        label: Vec::new(),
        constants: Vec::new(),
    }
}

#[test]
fn props_args_resolve_formulas_and_files() {
    use pomcheck::cli::common::PropsArgs;
    let dir = std::env::temp_dir().join(format!("pomcheck-propsargs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("grid.props");
    std::fs::write(
        &file,
        "\"reach\": Pmax=? [ F s=8 ]\nPmax=? [ G !\"trap\" ]\n",
    )
    .unwrap();
    let model_path = &margs(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/prism/grid.prism"
    ));
    let mut pomdp = model("grid.prism").pomdp;
    let args = PropsArgs {
        props: Some(file.to_str().unwrap().into()),
        property: None,
    };
    let q = args.queries(None, model_path, &mut pomdp).unwrap();
    assert_eq!(q.len(), 2);
    assert_eq!(
        (q[0].name.as_str(), q[0].ltl.as_str()),
        ("reach", "F(\"s=8\")")
    );
    assert_eq!(pomdp.labels.state["s=8"], pomdp.labels.state["goal"]);
    let one = PropsArgs {
        property: Some("2".into()),
        ..args.clone()
    };
    assert_eq!(
        one.queries(None, model_path, &mut pomdp).unwrap()[0].ltl,
        "G(!(\"trap\"))"
    );
    assert!(args
        .queries(Some("F \"goal\""), model_path, &mut pomdp)
        .is_err());
    let none = PropsArgs::default();
    let mut tiger = model("tiger.prism").pomdp;
    let q = none
        .queries(Some("F \"won\""), &margs("tiger.prism"), &mut tiger)
        .unwrap();
    assert_eq!(q[0].ltl, "(F \"won\") & G !\"__disabled\"");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let m = model("tiger.prism");
    for deep in [
        format!("{}\"won\"{}", "(".repeat(10_000), ")".repeat(10_000)),
        format!("{}\"won\"", "!".repeat(10_000)),
        format!("{}\"won\"", "F ".repeat(10_000)),
    ] {
        let e = props::parse_property(&format!("Pmax=? [ {deep} ]"), &m).unwrap_err();
        assert!(e.to_string().contains("nested"), "{e}");
    }
}
