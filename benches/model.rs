//! Benchmark: model (filled in by its issue).

fn main() {
    println!("no model benchmark yet");
}
