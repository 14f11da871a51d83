//! The printer: Spot syntax with the fewest parentheses the grammar of
//! [`super::parse`] needs, so that printing then parsing gives the same
//! syntax tree. Binary operators are spaced (`a U b`), prefix operators are
//! not separated from `!` (`!a`) but are from temporal operators (`F a`).

use super::parse::is_bare_atom;
use super::Formula;

/// Binding strength: 1 loosest (`->`), 6 prefix operators, 7 atoms.
fn level(f: &Formula) -> u8 {
    use Formula::*;
    match f {
        Implies(..) | Equiv(..) => 1,
        Or(..) => 2,
        Xor(..) => 3,
        And(..) => 4,
        Until(..) | Release(..) | WeakUntil(..) | StrongRelease(..) => 5,
        Not(_) | Next(_) | Finally(_) | Globally(_) => 6,
        True | False | Atom(_) => 7,
    }
}

/// Appends `f` to `out`.
pub(super) fn write(f: &Formula, out: &mut String) {
    write_at(f, 0, out)
}

/// Writes an atomic proposition, quoted when it would not lex back as itself.
pub(crate) fn write_atom(name: &str, out: &mut String) {
    if is_bare_atom(name) {
        out.push_str(name);
    } else {
        out.push('"');
        for c in name.chars() {
            if c == '"' || c == '\\' {
                out.push('\\');
            }
            out.push(c);
        }
        out.push('"');
    }
}

fn write_at(f: &Formula, min_level: u8, out: &mut String) {
    use Formula::*;
    let l = level(f);
    let parens = l < min_level;
    if parens {
        out.push('(');
    }
    match f {
        True => out.push_str("true"),
        False => out.push_str("false"),
        Atom(name) => write_atom(name, out),
        Not(a) => {
            out.push('!');
            write_at(a, 6, out);
        }
        Next(a) | Finally(a) | Globally(a) => {
            out.push_str(match f {
                Next(_) => "X ",
                Finally(_) => "F ",
                _ => "G ",
            });
            write_at(a, 6, out);
        }
        And(a, b)
        | Or(a, b)
        | Xor(a, b)
        | Implies(a, b)
        | Equiv(a, b)
        | Until(a, b)
        | Release(a, b)
        | WeakUntil(a, b)
        | StrongRelease(a, b) => {
            let op = match f {
                And(..) => " & ",
                Or(..) => " | ",
                Xor(..) => " xor ",
                Implies(..) => " -> ",
                Equiv(..) => " <-> ",
                Until(..) => " U ",
                Release(..) => " R ",
                WeakUntil(..) => " W ",
                _ => " M ",
            };
            let right_assoc = l == 1 || l == 5;
            let (left_min, right_min) = if right_assoc { (l + 1, l) } else { (l, l + 1) };
            write_at(a, left_min, out);
            out.push_str(op);
            write_at(b, right_min, out);
        }
    }
    if parens {
        out.push(')');
    }
}
