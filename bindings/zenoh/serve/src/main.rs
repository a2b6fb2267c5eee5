//! `inchworm-serve`: the inchworm environment server.
//!
//! ```text
//! inchworm-serve --listen tcp/127.0.0.1:7447
//! ready tcp/127.0.0.1:7447
//! ```
//! Stops gracefully on SIGINT or SIGTERM: queued requests get a shutting-down error, open
//! groups are closed, the session is closed, the exit status is 0.

use clap::Parser;
use inchworm_serve::{Server, ServerConfig};
use inchworm_zenoh::settings::Mode;
use inchworm_zenoh::{RemoteResult, Side};
use std::io::Write;
use std::path::PathBuf;

/// Hosts inchworm environment groups for remote clients over Zenoh. Defaults are safe:
/// listen on tcp/127.0.0.1:7447 only, multicast scouting off. Settings come from --config
/// (JSON5; or INCHWORM_CONFIG), then INCHWORM_* environment variables, then these flags.
/// Logs go to stderr (RUST_LOG or --log sets the filter, default info); stdout gets one
/// line, `ready <endpoint>`, once the server answers.
#[derive(Parser, Debug)]
#[command(name = "inchworm-serve", version)]
struct Args {
    /// Endpoint to listen on, e.g. tcp/127.0.0.1:7447 or tls/0.0.0.0:7447 (repeatable).
    #[arg(long)]
    listen: Vec<String>,
    /// Endpoint to connect to, e.g. a router's tcp/10.0.0.1:7447 (repeatable).
    #[arg(long)]
    connect: Vec<String>,
    /// Zenoh session mode: peer (default), client (through a router) or router.
    #[arg(long, value_parser = ["peer", "client", "router"])]
    mode: Option<String>,
    /// Server id in key expressions (default: host name and process id).
    #[arg(long)]
    id: Option<String>,
    /// JSON5 configuration file (see bindings/zenoh/README.md).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Simulator worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Close groups unused for this long (s).
    #[arg(long)]
    idle_timeout_s: Option<f64>,
    /// Answer requests that waited longer than this with a timeout error (s).
    #[arg(long)]
    request_timeout_s: Option<f64>,
    /// Most groups per client.
    #[arg(long)]
    max_groups_per_client: Option<usize>,
    /// Most environments over all groups.
    #[arg(long)]
    max_envs: Option<usize>,
    /// Run a step of an idle group in the network callback if its last step took at most
    /// this long (ms; 0: hand every request to the group's thread).
    #[arg(long)]
    inline_budget_ms: Option<f64>,
    /// Log filter (tracing's EnvFilter syntax), e.g. info or inchworm_serve=debug.
    #[arg(long)]
    log: Option<String>,
    /// Print the Zenoh configuration the settings make (JSON) and exit.
    #[arg(long)]
    print_config: bool,
}

fn configure(args: &Args) -> RemoteResult<ServerConfig> {
    let file = args.config.clone().or_else(|| std::env::var_os("INCHWORM_CONFIG").map(PathBuf::from));
    let mut config = match file {
        Some(path) => ServerConfig::from_file(&path)?,
        None => ServerConfig::default(),
    };
    config.apply_vars(|name| std::env::var(name).ok())?;
    if !args.listen.is_empty() {
        config.network.listen = Some(args.listen.clone());
    }
    if !args.connect.is_empty() {
        config.network.connect = Some(args.connect.clone());
    }
    if let Some(m) = &args.mode {
        config.network.mode = Some(match m.as_str() {
            "client" => Mode::Client,
            "router" => Mode::Router,
            _ => Mode::Peer,
        });
    }
    config.server_id = args.id.clone().or(config.server_id);
    config.threads = args.threads.or(config.threads);
    let l = &mut config.limits;
    l.idle_timeout_s = args.idle_timeout_s.unwrap_or(l.idle_timeout_s);
    l.request_timeout_s = args.request_timeout_s.unwrap_or(l.request_timeout_s);
    l.max_groups_per_client = args.max_groups_per_client.unwrap_or(l.max_groups_per_client);
    l.max_envs_per_server = args.max_envs.unwrap_or(l.max_envs_per_server);
    l.inline_budget_ms = args.inline_budget_ms.unwrap_or(l.inline_budget_ms);
    config.check()?;
    Ok(config)
}

fn init_logging(filter: Option<&str>) {
    let filter = filter.map(String::from).or_else(|| std::env::var("RUST_LOG").ok()).unwrap_or_else(|| "info".into());
    let filter =
        tracing_subscriber::EnvFilter::try_new(&filter).unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(false).init();
}

fn run(args: &Args) -> RemoteResult<()> {
    let config = configure(args)?;
    if args.print_config {
        println!("{}", serde_json::to_string_pretty(&config.network.zenoh_json(Side::Server)).unwrap_or_default());
        return Ok(());
    }
    if let Some(t) = config.threads {
        // Fails only if the pool exists already, which it cannot this early.
        let _ = rayon::ThreadPoolBuilder::new().num_threads(t).build_global();
    }
    let mut signals = signal_hook::iterator::Signals::new([signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM])
        .map_err(|e| inchworm_zenoh::RemoteError::config("signals", format!("cannot install the handlers: {e}")))?;
    let server = Server::start(&config)?;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "ready {}", server.endpoints().first().map_or("", String::as_str));
    let _ = out.flush();
    drop(out);
    let signal = signals.forever().next();
    tracing::info!(?signal, "signal received");
    server.shutdown();
    Ok(())
}

fn main() {
    let args = Args::parse();
    init_logging(args.log.as_deref());
    if let Err(e) = run(&args) {
        tracing::error!("{e}");
        eprintln!("inchworm-serve: {e}");
        std::process::exit(1);
    }
}
