//! Benchmark: translate (filled in by its issue).

fn main() {
    println!("no translate benchmark yet");
}
