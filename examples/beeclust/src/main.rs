//! `roost` with BEECLUST registered: every subcommand of roost, and
//! scenarios may name `[controller] name = "beeclust"`.
#![forbid(unsafe_code)]

fn main() -> std::process::ExitCode {
    if let Err(e) = roost_beeclust::register() {
        eprintln!("error: {e}");
        return std::process::ExitCode::from(2);
    }
    roost::main()
}
