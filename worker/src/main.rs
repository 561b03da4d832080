//! The `worker` binary: parses arguments and calls the library (`worker::cli`).

fn main() -> std::process::ExitCode {
    worker::cli::main()
}
