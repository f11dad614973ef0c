//! `roost view`: the live browser viewer, or the replay of a recorded run.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;

use crate::bail;
use crate::error::{Context, Result};
use clap::Args;
use roost_view::record::Replay;
use roost_view::server::{self, AllowedHost, Options, Source};
use roost_view::MAX_ROBOTS;

use super::run::ScenarioArgs;

/// `roost view` options.
#[derive(Args, Debug)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Seed of the first run (each tab starts with it; Reset draws new ones).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Port to listen on; 0 picks a free one.
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Address to listen on. Anything but loopback exposes the viewer (and
    /// its simulations) to the network.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    pub bind: IpAddr,
    /// Also answer requests whose Host header is NAME (with the served
    /// port, or PORT), e.g. the machine's name on the network or a proxy's.
    /// Repeatable. By default only localhost, 127.0.0.1 and [::1] (loopback
    /// and unspecified binds) and the bind address are answered, which
    /// defeats DNS rebinding.
    #[arg(long, value_name = "NAME[:PORT]")]
    pub allow_host: Vec<AllowedHost>,
    /// Play a trajectory file written by `roost run --record` instead of
    /// simulating.
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
}

pub fn main(args: ViewArgs) -> Result<()> {
    let source = match &args.replay {
        Some(path) => {
            let replay =
                Replay::open(path).with_context(|| format!("--replay {}", path.display()))?;
            Source::Replay(Arc::new(replay))
        }
        None => {
            let scenario = args.scenario.scenario()?;
            if scenario.robots > MAX_ROBOTS {
                bail!(
                    "--robots {}: the viewer simulates at most {MAX_ROBOTS} robots (use `roost render` for larger swarms)",
                    scenario.robots
                );
            }
            roost_pipeline::limits::check_memory(&scenario)?;
            Source::Live {
                scenario: Box::new(scenario),
                seed: args.seed,
            }
        }
    };
    if !args.bind.is_loopback() {
        note!(
            "warning: --bind {}: the viewer is reachable from the network; it has no authentication",
            args.bind
        );
        if args.allow_host.is_empty() {
            let names = if args.bind.is_unspecified() {
                format!("{}, localhost, 127.0.0.1 or [::1]", host_of(args.bind))
            } else {
                host_of(args.bind)
            };
            note!(
                "warning: --bind {}: only requests whose Host is {names} (with the served port) are answered; \
                 add the names clients use with --allow-host NAME[:PORT]",
                args.bind
            );
        }
    }
    let bind = SocketAddr::new(args.bind, args.port);
    let options = Options {
        allow_hosts: args.allow_host.clone(),
        ..Options::default()
    };
    server::run_blocking(bind, source, options, |running| {
        let addr = running.addr;
        // The first stdout line is a contract: tests and scripts parse it.
        // A closed stdout only loses the line; the server runs on.
        use std::io::Write;
        let mut stdout = std::io::stdout().lock();
        let _ = writeln!(
            stdout,
            "roost view: http://{}:{}/",
            host_of(addr.ip()),
            addr.port()
        );
        let _ = stdout.flush();
        if !args.bind.is_loopback() || !args.allow_host.is_empty() {
            note!("answering to Host {}", running.accepted_hosts.join(", "));
        }
        note!("(Ctrl-C stops the server)");
    })
    .with_context(|| format!("cannot serve on {bind}"))
}

/// An address as a URL or a Host header writes it.
fn host_of(ip: IpAddr) -> String {
    match ip {
        IpAddr::V6(ip) => format!("[{ip}]"),
        IpAddr::V4(ip) => ip.to_string(),
    }
}
