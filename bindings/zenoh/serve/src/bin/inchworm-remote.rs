//! `inchworm-remote`: a command-line client and network tool for inchworm servers.
//!
//! ```text
//! inchworm-remote servers                       # ids of the servers alive
//! inchworm-remote spec [--server ID]            # a server's spec (JSON)
//! inchworm-remote run --task RoofCrawl --num-envs 16 --steps 100 --seed 0
//! inchworm-remote router --listen tcp/10.0.0.1:7447   # a plain Zenoh router (scale-out)
//! inchworm-remote floor-serve --listen tcp/127.0.0.1:7450  # echo queryable (transport floor)
//! ```
//! Network settings: `--connect` (repeatable), `--mode`, `--user`/`--password`, `--tls-root-ca`,
//! then the `INCHWORM_*` environment variables of `inchworm_zenoh::settings`.

use clap::{Args, Parser, Subcommand};
use inchworm_wire::MakeRequest;
use inchworm_zenoh::settings::{AuthSettings, Mode, TlsSettings};
use inchworm_zenoh::{Client, ClientOptions, NetworkSettings, RemoteError, RemoteResult, Side};
use std::io::Write;
use std::time::{Duration, Instant};
use zenoh::Wait;

#[derive(Parser, Debug)]
#[command(name = "inchworm-remote", version, about = "Client and network tool for inchworm servers")]
struct Cli {
    #[command(flatten)]
    net: NetArgs,
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Debug)]
struct NetArgs {
    /// Endpoint to connect to (repeatable; default tcp/127.0.0.1:7447).
    #[arg(long, global = true)]
    connect: Vec<String>,
    /// Endpoint to listen on (router and floor-serve; repeatable).
    #[arg(long, global = true)]
    listen: Vec<String>,
    /// Session mode: peer (default) or client (through a router).
    #[arg(long, global = true, value_parser = ["peer", "client"])]
    mode: Option<String>,
    /// User name for user/password authentication.
    #[arg(long, global = true)]
    user: Option<String>,
    /// Password for user/password authentication.
    #[arg(long, global = true)]
    password: Option<String>,
    /// The CA certificate (PEM) that signed the server's TLS certificate.
    #[arg(long, global = true)]
    tls_root_ca: Option<String>,
    /// Longest wait for a reply (s).
    #[arg(long, global = true, default_value_t = 10.0)]
    timeout_s: f64,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the ids of the servers alive.
    Servers,
    /// Print a server's spec (JSON).
    Spec {
        /// Server id (default: the only one alive).
        #[arg(long)]
        server: Option<String>,
    },
    /// Make a group, reset it and step it with repeated actions; print one line per step.
    Run(RunArgs),
    /// Run a plain Zenoh router until SIGINT/SIGTERM (prints `ready <endpoint>`).
    Router,
    /// Answer every query under inchworm/floor/** with a reply of the asked size (the bare
    /// transport's floor for benchmarks); prints `ready <endpoint>`.
    FloorServe,
}

#[derive(Args, Debug)]
struct RunArgs {
    /// Server id (default: the only one alive).
    #[arg(long)]
    server: Option<String>,
    /// Task name.
    #[arg(long, default_value = "RoofCrawl")]
    task: String,
    /// Number of environments.
    #[arg(long, default_value_t = 4)]
    num_envs: u32,
    /// Steps to take.
    #[arg(long, default_value_t = 10)]
    steps: usize,
    /// Seed of environment 0.
    #[arg(long)]
    seed: Option<u64>,
    /// Options (a JSON object).
    #[arg(long, default_value = "{}")]
    options: String,
    /// Every action entry.
    #[arg(long, default_value_t = 0.3)]
    action: f32,
    /// After stepping, print `holding group <id>` and wait forever (tests kill the process).
    #[arg(long)]
    hold: bool,
}

fn network(net: &NetArgs) -> NetworkSettings {
    let mut s = NetworkSettings::default();
    let _ = s.apply_env();
    if !net.connect.is_empty() {
        s.connect = Some(net.connect.clone());
    }
    if !net.listen.is_empty() {
        s.listen = Some(net.listen.clone());
    }
    if let Some(m) = &net.mode {
        s.mode = Some(if m == "client" { Mode::Client } else { Mode::Peer });
    }
    if net.user.is_some() || net.password.is_some() {
        s.auth = Some(AuthSettings { user: net.user.clone(), password: net.password.clone(), dictionary_file: None });
    }
    if let Some(ca) = &net.tls_root_ca {
        s.tls = Some(TlsSettings { root_ca_certificate: Some(ca.clone()), ..TlsSettings::default() });
    }
    s
}

fn client(net: &NetArgs) -> RemoteResult<Client> {
    let timeout = Duration::from_secs_f64(net.timeout_s);
    Client::connect(&ClientOptions { network: network(net), timeout, connect_timeout: timeout })
}

fn server_of(client: &Client, server: &Option<String>) -> RemoteResult<String> {
    match server {
        Some(s) => Ok(s.clone()),
        None => client.only_server(),
    }
}

fn run(net: &NetArgs, args: &RunArgs) -> RemoteResult<()> {
    let client = client(net)?;
    let server = server_of(&client, &args.server)?;
    let options = serde_json::from_str(&args.options).map_err(|e| RemoteError::invalid("--options", e))?;
    let request = MakeRequest {
        task: args.task.clone(),
        num_envs: args.num_envs,
        options,
        autoreset_mode: "NextStep".into(),
        max_episode_steps: None,
        seed: args.seed,
    };
    let group = client.make(&server, &request)?;
    group.reset(None, None)?;
    let actions = vec![args.action; group.num_envs() * group.action_len()];
    let mut out = std::io::stdout().lock();
    for step in 0..args.steps {
        let t = Instant::now();
        let r = group.step(&actions, false)?;
        let _ = writeln!(out, "step {step} reward[0] {:.6} {:.3} ms", r.rewards[0], t.elapsed().as_secs_f64() * 1e3);
    }
    if args.hold {
        let _ = writeln!(out, "holding group {}", group.info().group_id);
        let _ = out.flush();
        loop {
            std::thread::sleep(Duration::from_secs(3600));
        }
    }
    group.close()
}

/// Opens a session of `mode` listening as asked, prints `ready`, waits for a signal.
fn serve_session(net: &NetArgs, mode: Mode, floor: bool) -> RemoteResult<()> {
    let mut settings = network(net);
    settings.mode = Some(mode);
    let endpoints = settings.listen_endpoints(Side::Server);
    let mut signals = signal_hook::iterator::Signals::new([signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM])
        .map_err(|e| RemoteError::config("signals", e))?;
    let session = zenoh::open(settings.zenoh_config(Side::Server)?)
        .wait()
        .map_err(|e| RemoteError::transport(endpoints.join(", "), format!("cannot open the session: {e}")))?;
    let _floor = if floor {
        let q = session
            .declare_queryable("inchworm/floor/**")
            .callback(|query| {
                // The reply's size is the key's last chunk (bytes).
                let size: usize =
                    query.key_expr().as_str().rsplit('/').next().and_then(|s| s.parse().ok()).unwrap_or(0);
                let _ = query.reply(query.key_expr().clone(), vec![0u8; size.min(64 << 20)]).wait();
            })
            .wait()
            .map_err(|e| RemoteError::transport("inchworm/floor/**", e))?;
        Some(q)
    } else {
        None
    };
    println!("ready {}", endpoints.first().map_or("", String::as_str));
    let _ = std::io::stdout().flush();
    let _ = signals.forever().next();
    let _ = session.close().wait();
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Servers => client(&cli.net).and_then(|c| c.wait_for_servers(1)).map(|ids| {
            ids.iter().for_each(|id| println!("{id}"));
        }),
        Command::Spec { server } => client(&cli.net).and_then(|c| {
            let s = server_of(&c, server)?;
            let spec = c.spec(&s)?;
            println!("{}", serde_json::to_string_pretty(&spec).unwrap_or_default());
            Ok(())
        }),
        Command::Run(args) => run(&cli.net, args),
        Command::Router => serve_session(&cli.net, Mode::Router, false),
        Command::FloorServe => serve_session(&cli.net, Mode::Peer, true),
    };
    if let Err(e) = result {
        eprintln!("inchworm-remote: {e}");
        std::process::exit(1);
    }
}
