//! Opening the zenoh session of a bridge: mutual TLS with the run's certificates (or plain
//! TCP, asked for by name), peers named explicitly (no multicast or gossip scouting),
//! reliable links whose senders block instead of dropping.

use std::path::{Path, PathBuf};

use sacnav_shared::BridgeConfig;
use zenoh::{Session, Wait};

/// How long a sender may wait for a receiver that takes nothing before the link is given up
/// (and with it what was queued): the replay may be restarting meanwhile.
const BLOCK_BEFORE_CLOSE: std::time::Duration = std::time::Duration::from_secs(60);
/// How long a peer may stay silent before it is taken for dead (a killed one is seen at once:
/// its TCP connection closes).
const LEASE_MS: u64 = 60_000;

/// Why a bridge's zenoh session could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// An endpoint is not `tls/HOST:PORT` (or `tcp/HOST:PORT` with plain TCP).
    #[error(
        "{endpoint:?} is not a zenoh endpoint this bridge uses: write {scheme}/HOST:PORT, e.g. {scheme}/10.0.0.5:7447"
    )]
    Endpoint {
        /// The endpoint given.
        endpoint: String,
        /// The scheme the link's security takes (`tls` or `tcp`).
        scheme: &'static str,
    },
    /// A TLS endpoint without the run's certificates in the config.
    #[error(
        "{0:?} needs the run's certificates: set bridge.ca_certificate, bridge.certificate \
         and bridge.private_key in the config (`sacnav-bridge certs` makes them)"
    )]
    NoCertificates(String),
    /// A plain TCP endpoint without `--plain-tcp`.
    #[error(
        "{0:?} is plain TCP: anyone who reaches the port could send frames as an admitted \
         export's collectors. Use tls/HOST:PORT with the run's certificates, or pass \
         --plain-tcp to mean it"
    )]
    PlainTcpNotAsked(String),
    /// A certificate or key file cannot be read, or holds no PEM block.
    #[error("{field} = {path}: {reason}")]
    File {
        /// The config field that names it.
        field: &'static str,
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// zenoh refused the configuration.
    #[error("zenoh refused the setting {key}: {reason}")]
    Config {
        /// The setting.
        key: &'static str,
        /// zenoh's message.
        reason: String,
    },
    /// zenoh could not open the session (e.g. the port to listen on is taken).
    #[error("zenoh could not open the session ({role} {endpoints:?}): {reason}")]
    Open {
        /// `listen on` or `connect to`.
        role: &'static str,
        /// The endpoints.
        endpoints: Vec<String>,
        /// zenoh's message.
        reason: String,
    },
}

/// Whether a session listens on its endpoints or connects to them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The import: others connect to it.
    Listen,
    /// The export: it connects (and reconnects, forever) to the import.
    Connect,
}

/// How a bridge's links are secured.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinkSecurity {
    /// Mutual TLS: each side shows a certificate of the run's authority and takes only a
    /// peer that shows one (`tls/` endpoints).
    Tls {
        /// The run's authority (PEM).
        ca_certificate: PathBuf,
        /// This side's certificate (PEM).
        certificate: PathBuf,
        /// Its private key (PEM).
        private_key: PathBuf,
    },
    /// Neither encryption nor authentication (`tcp/` endpoints), asked for with
    /// `--plain-tcp`.
    PlainTcp,
    /// Neither certificates nor `--plain-tcp`: no endpoint can be used.
    Unset,
}

impl LinkSecurity {
    /// TLS with the config's `[bridge]` certificates, or plain TCP when `plain_tcp` (which
    /// wins: it is asked for by name).
    pub fn from_config(bridge: &BridgeConfig, plain_tcp: bool) -> Self {
        if plain_tcp {
            return LinkSecurity::PlainTcp;
        }
        match (
            &bridge.ca_certificate,
            &bridge.certificate,
            &bridge.private_key,
        ) {
            (Some(ca), Some(cert), Some(key)) => LinkSecurity::Tls {
                ca_certificate: ca.clone(),
                certificate: cert.clone(),
                private_key: key.clone(),
            },
            _ => LinkSecurity::Unset,
        }
    }

    /// The argument that carries plain TCP on to a bridge process (none for TLS).
    pub fn plain_tcp_flag(&self) -> Option<&'static str> {
        matches!(self, LinkSecurity::PlainTcp).then_some("--plain-tcp")
    }
}

fn check_host_port(e: &str, addr: &str, scheme: &'static str) -> Result<(), SessionError> {
    let bad = || SessionError::Endpoint {
        endpoint: e.to_string(),
        scheme,
    };
    let (host, port) = addr.rsplit_once(':').ok_or_else(bad)?;
    if host.is_empty() || port.parse::<u16>().is_err() {
        return Err(bad());
    }
    Ok(())
}

/// Checks `e` against the link's security: `tls/HOST:PORT` with certificates,
/// `tcp/HOST:PORT` with plain TCP; a scheme the security does not take is refused, saying
/// what it needs.
pub fn check_endpoint(e: &str, security: &LinkSecurity) -> Result<(), SessionError> {
    if let Some(addr) = e.strip_prefix("tls/") {
        check_host_port(e, addr, "tls")?;
        return match security {
            LinkSecurity::Tls { .. } => Ok(()),
            LinkSecurity::PlainTcp => Err(SessionError::Endpoint {
                endpoint: e.to_string(),
                scheme: "tcp",
            }),
            LinkSecurity::Unset => Err(SessionError::NoCertificates(e.to_string())),
        };
    }
    if let Some(addr) = e.strip_prefix("tcp/") {
        check_host_port(e, addr, "tcp")?;
        return match security {
            LinkSecurity::PlainTcp => Ok(()),
            _ => Err(SessionError::PlainTcpNotAsked(e.to_string())),
        };
    }
    Err(SessionError::Endpoint {
        endpoint: e.to_string(),
        scheme: if matches!(security, LinkSecurity::PlainTcp) {
            "tcp"
        } else {
            "tls"
        },
    })
}

/// A PEM file the link needs, read once here so that a missing or empty one is named
/// before zenoh starts.
fn check_pem(field: &'static str, path: &Path) -> Result<String, SessionError> {
    let text = std::fs::read_to_string(path).map_err(|e| SessionError::File {
        field,
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    if !text.contains("-----BEGIN ") {
        return Err(SessionError::File {
            field,
            path: path.to_path_buf(),
            reason: "holds no PEM block".into(),
        });
    }
    path.canonicalize()
        .map(|p| p.display().to_string())
        .map_err(|e| SessionError::File {
            field,
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
}

fn set(config: &mut zenoh::Config, key: &'static str, json5: &str) -> Result<(), SessionError> {
    config
        .insert_json5(key, json5)
        .map_err(|e| SessionError::Config {
            key,
            reason: e.to_string(),
        })
}

fn json(text: &str) -> String {
    serde_json::Value::String(text.to_string()).to_string()
}

/// Opens a peer session that listens on or connects to `endpoints`, secured as `security`
/// says (see [`check_endpoint`]).
///
/// With TLS both sides show their certificate and check the other's against the run's
/// authority (zenoh's `enable_mtls`); an export also checks that the import's certificate
/// names the host it connects to. A peer without a certificate of the run's authority gets
/// no session: the handshake fails before any frame or registration passes.
///
/// Frames are large (35 KB by default) and must never be dropped: a blocked sender waits up to a
/// minute for the receiver (the replay may be restarting), and the lease is long enough
/// that a receiver busy passing frames on is not taken for dead. A peer that dies closes its
/// connection, which ends the session at once.
pub fn open_session(
    role: Role,
    endpoints: &[String],
    security: &LinkSecurity,
) -> Result<Session, SessionError> {
    for e in endpoints {
        check_endpoint(e, security)?;
    }
    let list = serde_json::to_string(endpoints).map_err(|e| SessionError::Config {
        key: "endpoints",
        reason: e.to_string(),
    })?;
    let mut config = zenoh::Config::default();
    set(&mut config, "mode", "\"peer\"")?;
    set(&mut config, "scouting/multicast/enabled", "false")?;
    set(&mut config, "scouting/gossip/enabled", "false")?;
    set(
        &mut config,
        "transport/link/tx/lease",
        &LEASE_MS.to_string(),
    )?;
    set(
        &mut config,
        "transport/link/tx/queue/congestion_control/block/wait_before_close",
        &BLOCK_BEFORE_CLOSE.as_micros().to_string(),
    )?;
    if let LinkSecurity::Tls {
        ca_certificate,
        certificate,
        private_key,
    } = security
    {
        let ca = check_pem("bridge.ca_certificate", ca_certificate)?;
        let cert = check_pem("bridge.certificate", certificate)?;
        let key = check_pem("bridge.private_key", private_key)?;
        set(
            &mut config,
            "transport/link/tls/root_ca_certificate",
            &json(&ca),
        )?;
        set(&mut config, "transport/link/tls/enable_mtls", "true")?;
        match role {
            Role::Listen => {
                set(
                    &mut config,
                    "transport/link/tls/listen_certificate",
                    &json(&cert),
                )?;
                set(
                    &mut config,
                    "transport/link/tls/listen_private_key",
                    &json(&key),
                )?;
            }
            Role::Connect => {
                set(
                    &mut config,
                    "transport/link/tls/connect_certificate",
                    &json(&cert),
                )?;
                set(
                    &mut config,
                    "transport/link/tls/connect_private_key",
                    &json(&key),
                )?;
                set(
                    &mut config,
                    "transport/link/tls/verify_name_on_connect",
                    "true",
                )?;
            }
        }
    }
    match role {
        Role::Listen => {
            set(&mut config, "listen/endpoints", &list)?;
            set(&mut config, "connect/endpoints", "[]")?;
        }
        Role::Connect => {
            set(&mut config, "listen/endpoints", "[]")?;
            set(&mut config, "connect/endpoints", &list)?;
            // Connect in the background and keep trying: the import may start later or
            // restart; the export waits for it.
            set(&mut config, "connect/timeout_ms", "-1")?;
            set(&mut config, "connect/exit_on_failure", "false")?;
            set(
                &mut config,
                "connect/retry",
                r#"{"period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2}"#,
            )?;
        }
    }
    zenoh::open(config).wait().map_err(|e| SessionError::Open {
        role: match role {
            Role::Listen => "listen on",
            Role::Connect => "connect to",
        },
        endpoints: endpoints.to_vec(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tls() -> LinkSecurity {
        LinkSecurity::Tls {
            ca_certificate: "ca.pem".into(),
            certificate: "me.pem".into(),
            private_key: "me-key.pem".into(),
        }
    }

    #[test]
    fn endpoints_must_match_the_links_security() {
        for good in ["tls/127.0.0.1:7447", "tls/[::1]:0", "tls/host.lan:80"] {
            assert!(check_endpoint(good, &tls()).is_ok(), "{good}");
            let plain = good.replace("tls/", "tcp/");
            assert!(
                check_endpoint(&plain, &LinkSecurity::PlainTcp).is_ok(),
                "{plain}"
            );
        }
        for bad in [
            "127.0.0.1:7447",
            "udp/1.2.3.4:5",
            "tls/:5",
            "tls/h:port",
            "tls/h",
        ] {
            assert!(
                matches!(
                    check_endpoint(bad, &tls()),
                    Err(SessionError::Endpoint { scheme: "tls", .. })
                ),
                "{bad}"
            );
        }
        // Plain TCP only when asked for; TLS only with certificates.
        for security in [tls(), LinkSecurity::Unset] {
            let e = check_endpoint("tcp/10.0.0.5:7447", &security).unwrap_err();
            assert!(matches!(e, SessionError::PlainTcpNotAsked(_)), "{e}");
            assert!(e.to_string().contains("--plain-tcp"), "{e}");
        }
        let e = check_endpoint("tls/10.0.0.5:7447", &LinkSecurity::Unset).unwrap_err();
        assert!(e.to_string().contains("bridge.ca_certificate"), "{e}");
        assert!(check_endpoint("tls/10.0.0.5:7447", &LinkSecurity::PlainTcp).is_err());
    }

    #[test]
    fn plain_tcp_is_what_the_flag_asks_and_tls_what_the_config_holds() {
        let none = BridgeConfig::default();
        assert_eq!(LinkSecurity::from_config(&none, false), LinkSecurity::Unset);
        assert_eq!(
            LinkSecurity::from_config(&none, true),
            LinkSecurity::PlainTcp
        );
        let certs = BridgeConfig {
            ca_certificate: Some("ca.pem".into()),
            certificate: Some("me.pem".into()),
            private_key: Some("me-key.pem".into()),
        };
        assert_eq!(LinkSecurity::from_config(&certs, false), tls());
        assert_eq!(
            LinkSecurity::from_config(&certs, true),
            LinkSecurity::PlainTcp
        );
        assert_eq!(tls().plain_tcp_flag(), None);
        assert_eq!(LinkSecurity::PlainTcp.plain_tcp_flag(), Some("--plain-tcp"));
    }
}
