//! The parser and printer of Spot's LTL syntax: every operator and alias,
//! precedence and associativity as in Spot's grammar (`parsetl.yy`:
//! `%right OP_IMPLIES OP_EQUIV`, `%left OP_OR`, `%left OP_XOR`,
//! `%left OP_AND`, `%right OP_U OP_R OP_M OP_W`, then the prefix
//! operators), round trips and bad input.

use pomcheck::ltl::{parse, parse_bytes, random, Formula};
use rand::rngs::StdRng;
use rand::SeedableRng;

fn p(s: &str) -> Formula {
    parse(s).unwrap_or_else(|e| panic!("{s}: {}", e.render(s)))
}

fn a(n: &str) -> Box<Formula> {
    Box::new(Formula::atom(n))
}

#[test]
fn aliases_parse_to_the_same_tree() {
    let groups: &[&[&str]] = &[
        &["true", "1"],
        &["false", "0"],
        &["!a", "~a"],
        &["a & b", "a && b", "a /\\ b"],
        &["a | b", "a || b", "a \\/ b"],
        &["a -> b", "a => b"],
        &["a <-> b", "a <=> b"],
        &["a xor b", "a ^ b"],
        &["F a", "<> a", "Fa"],
        &["G a", "[] a", "Ga"],
        &["X a", "Xa"],
        &["G F a", "GFa", "[]<>a"],
    ];
    for g in groups {
        let first = p(g[0]);
        for s in &g[1..] {
            assert_eq!(p(s), first, "{s} vs {}", g[0]);
        }
    }
}

#[test]
fn every_operator_builds_its_node() {
    use Formula::*;
    assert_eq!(p("a U b"), Until(a("a"), a("b")));
    assert_eq!(p("a R b"), Release(a("a"), a("b")));
    assert_eq!(p("a W b"), WeakUntil(a("a"), a("b")));
    assert_eq!(p("a M b"), StrongRelease(a("a"), a("b")));
    assert_eq!(p("X a"), Next(a("a")));
    assert_eq!(p("a xor b"), Xor(a("a"), a("b")));
    assert_eq!(p("a <-> b"), Equiv(a("a"), a("b")));
    assert_eq!(p("\"a b\""), Formula::atom("a b"));
    assert_eq!(p("\"U\" U \"x\\\"y\""), Until(a("U"), a("x\"y")));
    assert_eq!(p("C"), Formula::atom("C"));
    assert_eq!(p("p0.x_1"), Formula::atom("p0.x_1"));
}

#[test]
fn precedence_and_associativity_follow_spot() {
    let same = |x: &str, y: &str| assert_eq!(p(x), p(y), "{x} should read as {y}");
    // Binary temporal operators are right-associative and bind tighter
    // than the Boolean ones.
    same("a U b U c", "a U (b U c)");
    same("a R b W c M d", "a R (b W (c M d))");
    same("a U b & c", "(a U b) & c");
    same("a & b U c", "a & (b U c)");
    same("!C U A & !C U B", "((!C) U A) & ((!C) U B)");
    // Prefix operators bind tighter than binary ones.
    same("!a U b", "(!a) U b");
    same("F a U b", "(F a) U b");
    same("X a & b", "(X a) & b");
    same("G !a | b", "(G !a) | b");
    // & over xor over | over -> and <->.
    same("a | b & c", "a | (b & c)");
    same("a xor b & c", "a xor (b & c)");
    same("a | b xor c", "a | (b xor c)");
    same("a -> b | c", "a -> (b | c)");
    // Left-associative &, |, xor; right-associative -> and <-> (one level).
    same("a & b & c", "(a & b) & c");
    same("a | b | c", "(a | b) | c");
    same("a xor b xor c", "(a xor b) xor c");
    same("a -> b -> c", "a -> (b -> c)");
    same("a <-> b -> c", "a <-> (b -> c)");
    same("a -> b <-> c", "a -> (b <-> c)");
}

#[test]
fn printing_uses_few_parentheses_and_round_trips() {
    for (src, printed) in [
        ("(a U (b U c))", "a U b U c"),
        ("((a U b) U c)", "(a U b) U c"),
        ("((a & b) & c)", "a & b & c"),
        ("(a & (b & c))", "a & (b & c)"),
        ("!(a U b)", "!(a U b)"),
        ("G(a -> F b)", "G (a -> F b)"),
        ("[]<>a", "G F a"),
        ("\"Foo\" & \"a b\"", "\"Foo\" & \"a b\""),
        ("1 & 0", "true & false"),
    ] {
        assert_eq!(p(src).to_string(), printed, "printing {src}");
    }
    let mut rng = StdRng::seed_from_u64(7);
    let config = random::Config {
        aps: vec!["a".into(), "b".into(), "Foo".into(), "x y".into()],
        max_size: 25,
    };
    for _ in 0..5000 {
        let f = random::formula(&mut rng, &config);
        let s = f.to_string();
        assert_eq!(p(&s), f, "round trip of {s}");
    }
}

#[test]
fn bad_input_is_an_error_with_a_column() {
    for (src, column, needle) in [
        ("", 1, "empty formula"),
        ("   ", 1, "empty formula"),
        ("a U", 4, "expected a formula after 'U'"),
        ("(a & b", 7, "expected ')'"),
        ("a & b)", 6, "unbalanced ')'"),
        ("a $ b", 3, "unexpected character '$'"),
        ("a b", 3, "expected an operator"),
        ("a & & b", 5, "expected a formula after '&'"),
        ("\"abc", 1, "unterminated"),
        ("2a", 1, "digit"),
        ("()", 2, "expected a formula after '('"),
    ] {
        let e = parse(src).expect_err(src);
        assert_eq!(e.column(), column, "{src}: {e}");
        assert!(e.to_string().contains(needle), "{src}: {e}");
    }
    let e = parse("a U").unwrap_err();
    assert_eq!(
        e.render("a U"),
        "column 4: expected a formula after 'U'\n  a U\n     ^"
    );
}

#[test]
fn deep_nesting_is_refused_without_overflow() {
    let n = 10_000;
    let parens = format!("{}a{}", "(".repeat(n), ")".repeat(n));
    let nots = format!("{}a", "!".repeat(n));
    let chain = vec!["a"; n].join(" & ");
    let until = vec!["a"; n].join(" U ");
    let nested_g = "G(".repeat(n) + "a" + &")".repeat(n);
    for src in [parens, nots, chain, until, nested_g] {
        let e = parse(&src).expect_err("too deep");
        assert!(e.to_string().contains("formula too deep"), "{e}");
    }
    // Just under the limit parses.
    let ok = format!("{}a", "!".repeat(999));
    assert!(parse(&ok).is_ok());
}

#[test]
fn non_utf8_is_an_error() {
    let e = parse_bytes(b"a & \xff").unwrap_err();
    assert_eq!(e.column(), 5);
    assert!(e.to_string().contains("utf-8"));
    assert_eq!(parse_bytes(b"a & b").unwrap(), p("a & b"));
}

#[test]
fn helpers() {
    let f = p("G(b -> F a) & c U b");
    assert_eq!(f.atoms(), vec!["a", "b", "c"]);
    assert!(!f.is_propositional());
    let g = p("a & !b | c");
    assert!(g.is_propositional());
    assert!(g.eval_propositional(&|x| x == "a"));
    assert!(!g.eval_propositional(&|x| x == "b"));
    let r = p("!det U b").as_reachability().unwrap();
    assert_eq!(r.stay, Some(p("!det")));
    assert_eq!(r.goal, p("b"));
    let r = p("F (good & exit)").as_reachability().unwrap();
    assert_eq!(r.stay, None);
    assert!(p("F good & F exit").as_reachability().is_none());
    assert!(p("F G good").as_reachability().is_none());
}
