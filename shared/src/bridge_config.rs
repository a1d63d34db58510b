//! The `[bridge]` table: the certificates of a run's bridge (mutual TLS between the import
//! and its exports).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::config_error::{ConfigError, field_err};

/// The `[bridge]` table: PEM files of the run's certificate authority and of this machine's
/// bridge. With `tls/HOST:PORT` endpoints the import takes only exports whose certificate
/// the run's authority signed, and an export talks only to an import whose certificate it
/// signed; `sacnav-bridge certs` makes them. Paths are read as given (relative ones from the
/// bridge's working directory). Default: none of them, which leaves the bridge to plain TCP
/// behind its explicit `--plain-tcp`.
///
/// ```toml
/// [bridge]
/// ca_certificate = "certs/ca.pem"
/// certificate = "certs/import.pem"
/// private_key = "certs/import-key.pem"
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BridgeConfig {
    /// The run's certificate authority (PEM): the one certificate either side trusts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ca_certificate: Option<PathBuf>,
    /// This machine's bridge certificate (PEM), signed by `ca_certificate`; it names the
    /// hosts an export connects to (for the import's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<PathBuf>,
    /// The private key of `certificate` (PEM, PKCS #8), readable by its user alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub private_key: Option<PathBuf>,
}

impl BridgeConfig {
    /// The three files set together or not at all; the error names the first missing one.
    pub fn check(&self) -> Result<(), ConfigError> {
        let fields = [
            ("bridge.ca_certificate", &self.ca_certificate),
            ("bridge.certificate", &self.certificate),
            ("bridge.private_key", &self.private_key),
        ];
        let set = fields.iter().filter(|(_, v)| v.is_some()).count();
        if set == 0 || set == fields.len() {
            return Ok(());
        }
        let (missing, _) = fields
            .iter()
            .find(|(_, v)| v.is_none())
            .copied()
            .unwrap_or(fields[0]);
        Err(field_err(
            missing,
            "(not set)",
            "bridge.ca_certificate, bridge.certificate and bridge.private_key go together: \
             set all three for TLS, or none",
        ))
    }

    /// Whether the certificates are set (TLS endpoints can be used).
    pub fn has_certificates(&self) -> bool {
        self.ca_certificate.is_some() && self.certificate.is_some() && self.private_key.is_some()
    }
}
