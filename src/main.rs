//! The `pomcheck` command-line tool: a thin shell around [`pomcheck::cli`].

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    restore_sigpipe();
    std::process::exit(pomcheck::cli::main());
}

/// Puts back the default action of `SIGPIPE`, which the Rust runtime sets to
/// "ignore": `pomcheck table | head` should end quietly when `head` closes
/// the pipe, as `cat` does, rather than panic in the next `println!`.
#[cfg(all(unix, not(target_arch = "wasm32")))]
fn restore_sigpipe() {
    // SAFETY: `signal` with `SIG_DFL` only changes the disposition of one
    // signal; it runs first in `main`, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(any(unix, target_arch = "wasm32")))]
fn restore_sigpipe() {}

#[cfg(target_arch = "wasm32")]
fn main() {}
