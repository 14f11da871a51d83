//! Reading speed of a large flattened PRISM POMDP, generated here (not
//! committed as data): `n` states `s`, 170 observations `o = s mod 170`,
//! four actions per state with three branches each, like a benchmark
//! exported by a flattening tool.
//!
//! The 2 MB measurement is ignored by default; run it in release with
//! `cargo test --release --test prism_speed -- --ignored --nocapture`.

use pomcheck::model::prism;

fn generate(n: usize, n_obs: usize) -> String {
    let mut out = String::with_capacity(n * 400);
    out.push_str("// generated: flattened POMDP for the reading benchmark\npomdp\n\nobservables o endobservables\n\n");
    out.push_str("module flat\n");
    out.push_str(&format!(
        "  s : [0..{}] init 0;\n  o : [0..{}] init 0;\n",
        n - 1,
        n_obs - 1
    ));
    let mut x: u64 = 0x2545_F491_4F6C_DD1D;
    let mut next = |m: usize| {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x % m as u64) as usize
    };
    for s in 0..n {
        for a in ["north", "south", "east"] {
            let t1 = (s + 1) % n;
            let t2 = next(n);
            let t3 = next(n);
            out.push_str(&format!(
                "  [{a}] s={s} -> 0.8 : (s'={t1}) & (o'={}) + 0.15 : (s'={t2}) & (o'={}) + 1/20 : (s'={t3}) & (o'={});\n",
                t1 % n_obs,
                t2 % n_obs,
                t3 % n_obs
            ));
        }
    }
    out.push_str("endmodule\n\nlabel \"goal\" = ");
    let goals: Vec<String> = (0..50).map(|k| format!("s={}", n - 1 - 7 * k)).collect();
    out.push_str(&goals.join(" | "));
    out.push_str(";\nlabel \"start\" = s=0 & o=0;\n");
    out
}

fn measure(n: usize) -> (usize, f64) {
    let text = generate(n, 170);
    let t = std::time::Instant::now();
    let m = prism::parse(&text).unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert_eq!(m.pomdp.n_states(), n);
    assert_eq!(m.pomdp.n_observations(), 170.min(n));
    assert_eq!(m.pomdp.n_actions(), 3);
    assert_eq!(m.pomdp.labels.state["goal"].len(), 50);
    assert_eq!(m.sink, None);
    (text.len(), secs)
}

#[test]
fn generated_model_reads() {
    let (bytes, secs) = measure(700);
    assert!(bytes > 100_000);
    eprintln!("700 states, {bytes} bytes: {secs:.3} s");
}

#[test]
#[ignore = "speed measurement; run in release"]
fn two_megabytes_under_a_second() {
    // The machine is shared: report the best and the median of five runs.
    let mut times = Vec::new();
    let mut bytes = 0;
    for _ in 0..5 {
        let (b, secs) = measure(7000);
        bytes = b;
        times.push(secs);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "prism::parse: 7000 states, 170 observations, {:.2} MB: best {:.3} s, median {:.3} s",
        bytes as f64 / 1e6,
        times[0],
        times[2]
    );
    assert!(times[0] < 1.0, "{times:?}");
}
