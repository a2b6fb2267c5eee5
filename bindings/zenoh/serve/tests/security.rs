//! Security: by default nothing listens beyond loopback and nothing scouts by multicast;
//! the secured deployment (TLS with certificates made here, user/password authentication and
//! Zenoh's access control) serves the trainer, limits the viewer to the spec and refuses a
//! client without credentials.

mod common;

use common::*;
use inchworm_wire::ErrorCode;
use inchworm_zenoh::settings::{AuthSettings, TlsSettings};
use inchworm_zenoh::{Client, ClientOptions, NetworkSettings};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// `(inode, local address hex, state hex)` of the sockets in `/proc/<pid>/net/<table>`.
fn socket_table(pid: u32, table: &str) -> Vec<(u64, String, String)> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/net/{table}")).unwrap_or_default();
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            Some((f.get(9)?.parse().ok()?, f.get(1)?.to_string(), f.get(3)?.to_string()))
        })
        .collect()
}

/// The socket inodes a process holds.
fn socket_inodes(pid: u32) -> Vec<u64> {
    std::fs::read_dir(format!("/proc/{pid}/fd"))
        .unwrap()
        .filter_map(|e| std::fs::read_link(e.ok()?.path()).ok())
        .filter_map(|t| t.to_str()?.strip_prefix("socket:[")?.strip_suffix(']')?.parse().ok())
        .collect()
}

#[test]
fn by_default_nothing_listens_beyond_loopback_and_nothing_scouts() {
    // The default configuration, as the server would use it.
    let out = Command::new(SERVE).arg("--print-config").env_clear().output().unwrap();
    assert!(out.status.success());
    let config: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(config["listen"]["endpoints"], serde_json::json!(["tcp/127.0.0.1:7447"]), "{config}");
    assert_eq!(config["connect"]["endpoints"], serde_json::json!([]));
    assert_eq!(config["scouting"]["multicast"]["enabled"], serde_json::json!(false));
    assert_eq!(config["scouting"]["gossip"]["enabled"], serde_json::json!(false));
    // A running server with the defaults (on a free port): its only listening socket is on
    // 127.0.0.1, and it has no UDP socket (no multicast scouting).
    let server = ServerProcess::start("defaults", &[]);
    let pid = server.child.id();
    let c = client(&server.endpoint);
    c.only_server().unwrap();
    let mine = socket_inodes(pid);
    let port = server.endpoint.rsplit(':').next().unwrap().parse::<u16>().unwrap();
    let listening: Vec<String> = ["tcp", "tcp6"]
        .iter()
        .flat_map(|t| socket_table(pid, t))
        .filter(|(inode, _, state)| mine.contains(inode) && state == "0A")
        .map(|(_, addr, _)| addr)
        .collect();
    assert_eq!(listening, vec![format!("0100007F:{port:04X}")], "listening sockets");
    let udp: Vec<_> =
        ["udp", "udp6"].iter().flat_map(|t| socket_table(pid, t)).filter(|(i, _, _)| mine.contains(i)).collect();
    assert!(udp.is_empty(), "UDP sockets (scouting?): {udp:?}");
}

fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl").args(args).current_dir(dir).output().expect("openssl runs");
    assert!(out.status.success(), "openssl {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// A CA and a server certificate for localhost / 127.0.0.1, made for this test.
fn certificates(dir: &Path) {
    let ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"];
    openssl(
        dir,
        &[
            &["req", "-x509"],
            &ec[..],
            &["-keyout", "ca.key", "-out", "ca.pem", "-days", "2", "-subj", "/CN=inchworm test CA"],
        ]
        .concat(),
    );
    openssl(
        dir,
        &[&["req"], &ec[..], &["-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=localhost"]].concat(),
    );
    std::fs::write(
        dir.join("ext.cnf"),
        "subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=CA:FALSE\nkeyUsage=digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth\n",
    )
    .unwrap();
    openssl(
        dir,
        &[
            "x509",
            "-req",
            "-in",
            "server.csr",
            "-CA",
            "ca.pem",
            "-CAkey",
            "ca.key",
            "-CAcreateserial",
            "-out",
            "server.pem",
            "-days",
            "2",
            "-extfile",
            "ext.cnf",
        ],
    );
}

/// The secured server's configuration: TLS, a credentials file and an access-control policy
/// (the trainer may do everything under inchworm/v1, the viewer only read the spec).
fn secured_config(dir: &Path, endpoint: &str) -> PathBuf {
    std::fs::write(dir.join("users.txt"), "trainer:s3cret\nviewer:look\n").unwrap();
    let p = |f: &str| dir.join(f).display().to_string();
    let everything = [
        "query",
        "reply",
        "declare_queryable",
        "liveliness_token",
        "liveliness_query",
        "declare_liveliness_subscriber",
    ];
    let config = serde_json::json!({
        "server_id": "secure",
        "network": {
            "listen": [endpoint],
            "tls": { "listen_certificate": p("server.pem"), "listen_private_key": p("server.key"), "root_ca_certificate": p("ca.pem") },
            "auth": { "dictionary_file": p("users.txt") },
            "access_control": {
                "enabled": true,
                "default_permission": "deny",
                "rules": [
                    { "id": "all", "messages": everything, "flows": ["ingress", "egress"], "permission": "allow", "key_exprs": ["inchworm/v1/**"] },
                    { "id": "spec", "messages": ["query"], "flows": ["ingress"], "permission": "allow", "key_exprs": ["inchworm/v1/*/spec"] },
                    { "id": "see", "messages": &everything[1..], "flows": ["ingress", "egress"], "permission": "allow", "key_exprs": ["inchworm/v1/**"] },
                ],
                "subjects": [ { "id": "trainers", "usernames": ["trainer"] }, { "id": "viewers", "usernames": ["viewer"] } ],
                "policies": [ { "rules": ["all"], "subjects": ["trainers"] }, { "rules": ["spec", "see"], "subjects": ["viewers"] } ],
            },
        },
    });
    let path = dir.join("server.json5");
    std::fs::write(&path, serde_json::to_string_pretty(&config).unwrap()).unwrap();
    path
}

fn secure_client(endpoint: &str, ca: Option<&Path>, user: Option<(&str, &str)>) -> ClientOptions {
    let network = NetworkSettings {
        connect: Some(vec![endpoint.to_string()]),
        tls: ca.map(|ca| TlsSettings { root_ca_certificate: Some(ca.display().to_string()), ..TlsSettings::default() }),
        auth: user.map(|(u, p)| AuthSettings { user: Some(u.into()), password: Some(p.into()), dictionary_file: None }),
        ..NetworkSettings::default()
    };
    ClientOptions { network, timeout: Duration::from_secs(3), connect_timeout: Duration::from_secs(4) }
}

#[test]
fn tls_credentials_and_access_control_admit_only_who_they_should() {
    secured_server_admits_only_who_it_should(false);
}

/// Issue 10's bug, fixed: while refused clients handshake, zenoh-link-tls 1.10 sometimes fails
/// the trainer's live TLS link on the server ("TX task failed: handshake not complete"); Zenoh
/// reconnects it within milliseconds and the trainer's liveliness token comes back, but the
/// server used to reap its groups on the token's first disappearance. Now a client keeps its
/// groups for the reconnect grace (2 s).
#[test]
fn refused_clients_do_not_disturb_an_admitted_ones_group() {
    secured_server_admits_only_who_it_should(true);
}

/// The secured server admits the trainer and the viewer (each to what its role allows) and
/// refuses a client without credentials, with a wrong password, without the CA or over plain
/// TCP; with `check_group_survives`, the trainer's group must still step afterwards.
fn secured_server_admits_only_who_it_should(check_group_survives: bool) {
    // One directory per test: the two tests run at once and each writes its certificates.
    let dir = std::env::temp_dir().join(format!("inchworm-tls-{}-{check_group_survives}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    certificates(&dir);
    let port = free_port();
    let endpoint = format!("tls/localhost:{port}");
    let config = secured_config(&dir, &format!("tls/127.0.0.1:{port}"));
    let _server = ServerProcess::spawn(
        {
            let mut c = Command::new(SERVE);
            c.args(["--config", config.to_str().unwrap()]);
            c
        },
        &format!("tls/127.0.0.1:{port}"),
        "secure",
    );
    let ca = dir.join("ca.pem");
    // The trainer: TLS with the CA, right credentials: everything works.
    let trainer = Client::connect(&secure_client(&endpoint, Some(&ca), Some(("trainer", "s3cret")))).unwrap();
    assert_eq!(trainer.only_server().unwrap(), "secure");
    let g = trainer.make("secure", &make_request("TargetShape", 2, "NextStep", Some(1))).unwrap();
    g.reset(None, None).unwrap();
    g.step(&[0.1; 10], false).unwrap();
    // The viewer: may read the spec, may not make groups.
    let viewer = Client::connect(&secure_client(&endpoint, Some(&ca), Some(("viewer", "look")))).unwrap();
    assert_eq!(viewer.spec("secure").unwrap().server_id, "secure");
    let e =
        viewer.make("secure", &make_request("TargetShape", 1, "NextStep", None)).err().expect("the viewer is refused");
    assert!(
        e.code().is_none() || e.code() == Some(ErrorCode::Internal),
        "refused by access control, not by the server: {e}"
    );
    // Refused: no credentials, a wrong password, no trusted CA, plain TCP to the TLS port.
    let refused = [
        ("no credentials", secure_client(&endpoint, Some(&ca), None)),
        ("wrong password", secure_client(&endpoint, Some(&ca), Some(("trainer", "guess")))),
        ("untrusted certificate", secure_client(&endpoint, None, Some(("trainer", "s3cret")))),
        ("plain tcp", secure_client(&format!("tcp/127.0.0.1:{port}"), None, Some(("trainer", "s3cret")))),
    ];
    for (name, mut options) in refused {
        // Refused clients give up after 1.5 s (they are refused either way).
        options.connect_timeout = Duration::from_millis(1500);
        let outcome = Client::connect(&options).and_then(|c| c.wait_for_servers(1));
        assert!(outcome.is_err(), "{name}: admitted");
        eprintln!("{name}: {}", outcome.unwrap_err());
    }
    if check_group_survives {
        // The trainer's group was not disturbed.
        g.step(&[0.1; 10], false).unwrap();
    }
    std::fs::remove_dir_all(dir).ok();
}
