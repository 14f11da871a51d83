use pomcheck::automaton::{merge, translate};
use pomcheck::ltl::parse;
fn main() {
    for t in std::env::args().skip(1) {
        let f = parse(&t).unwrap();
        let t0 = web_time::Instant::now();
        let d = translate(&f).unwrap();
        let t1 = t0.elapsed().as_secs_f64() * 1e3;
        let t0 = web_time::Instant::now();
        let r = merge::reduce(&d);
        let t2 = t0.elapsed().as_secs_f64() * 1e3;
        println!(
            "{} states {} -> {}  translate {t1:.1} ms, extra reduce {t2:.1} ms",
            t, d.n_states, r.n_states
        );
    }
}
