//! `roost`: the command-line tool (the library's [`roost::main`]).
#![forbid(unsafe_code)]

fn main() -> std::process::ExitCode {
    roost::main()
}
