//! Opening the zenoh session of a bridge: TCP only, peers named explicitly (no multicast or
//! gossip scouting), reliable links whose senders block instead of dropping.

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
    /// An endpoint is not `tcp/HOST:PORT`.
    #[error("{0:?} is not a zenoh TCP endpoint: write tcp/HOST:PORT, e.g. tcp/10.0.0.5:7447")]
    Endpoint(String),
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

fn check_endpoint(e: &str) -> Result<(), SessionError> {
    let bad = || SessionError::Endpoint(e.to_string());
    let addr = e.strip_prefix("tcp/").ok_or_else(bad)?;
    let (host, port) = addr.rsplit_once(':').ok_or_else(bad)?;
    if host.is_empty() || port.parse::<u16>().is_err() {
        return Err(bad());
    }
    Ok(())
}

fn set(config: &mut zenoh::Config, key: &'static str, json5: &str) -> Result<(), SessionError> {
    config
        .insert_json5(key, json5)
        .map_err(|e| SessionError::Config {
            key,
            reason: e.to_string(),
        })
}

/// Opens a peer session that listens on or connects to `endpoints` (`tcp/HOST:PORT`).
///
/// Frames are large (35 KB by default) and must never be dropped: a blocked sender waits up to a
/// minute for the receiver (the replay may be restarting), and the lease is long enough
/// that a receiver busy passing frames on is not taken for dead. A peer that dies closes its
/// TCP connection, which ends the session at once.
pub fn open_session(role: Role, endpoints: &[String]) -> Result<Session, SessionError> {
    for e in endpoints {
        check_endpoint(e)?;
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

    #[test]
    fn endpoints_must_be_tcp_host_port() {
        for good in ["tcp/127.0.0.1:7447", "tcp/[::1]:0", "tcp/host.lan:80"] {
            assert!(check_endpoint(good).is_ok(), "{good}");
        }
        for bad in [
            "127.0.0.1:7447",
            "udp/1.2.3.4:5",
            "tcp/:5",
            "tcp/h:port",
            "tcp/h",
        ] {
            assert!(
                matches!(check_endpoint(bad), Err(SessionError::Endpoint(_))),
                "{bad}"
            );
        }
    }
}
