//! The `pomcheck` command-line tool: a thin shell around [`pomcheck::cli`].

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    std::process::exit(pomcheck::cli::main());
}

#[cfg(target_arch = "wasm32")]
fn main() {}
