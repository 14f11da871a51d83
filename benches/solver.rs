//! Benchmark: solver (filled in by its issue).

fn main() {
    println!("no solver benchmark yet");
}
