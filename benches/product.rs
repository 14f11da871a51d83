//! Benchmark: product (filled in by its issue).

fn main() {
    println!("no product benchmark yet");
}
