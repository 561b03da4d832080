//! The `coordinator` binary: the command line lives in the library ([`coordinator::cli`]).

fn main() -> std::process::ExitCode {
    coordinator::cli::main()
}
