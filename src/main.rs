//! The `emns` command: parse arguments, run, map errors to exit codes (2 = usage/input).

fn main() {
    std::process::exit(emns::cli::main());
}
