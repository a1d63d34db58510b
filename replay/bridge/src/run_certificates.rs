//! Making a run's certificates: an authority of its own, the import's certificate (naming
//! the hosts the exports connect to) and one certificate for each export, all PEM.

use std::path::{Path, PathBuf};

use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};

use crate::bridge_keys::{NameError, check_name};

/// Why a run's certificates could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CertificatesError {
    /// The folder holds a run's authority already.
    #[error(
        "{0} exists: a run's certificates are made once; to add an export later, sign its \
         certificate with the ca-key.pem beside it (openssl, see the README)"
    )]
    Exists(PathBuf),
    /// No host for the import's certificate.
    #[error(
        "the import's certificate must name at least one host the exports connect to (--import-host)"
    )]
    NoHost,
    /// An export name cannot be used (it names files and is checked as export names are).
    #[error(transparent)]
    Name(#[from] NameError),
    /// Two exports, or an export and the import, share a name.
    #[error("the name {0:?} is given twice")]
    Duplicate(String),
    /// A host is neither an IP address nor a DNS name.
    #[error("{host:?} cannot be named in a certificate: {reason}")]
    Host {
        /// The host.
        host: String,
        /// rcgen's message.
        reason: String,
    },
    /// Making a key or signing failed.
    #[error("making the {what}: {reason}")]
    Make {
        /// What was being made.
        what: String,
        /// rcgen's message.
        reason: String,
    },
    /// A file could not be written.
    #[error("writing {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// One party's files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IssuedPair {
    /// Its name (`import`, or the export's).
    pub name: String,
    /// Its certificate.
    pub certificate: PathBuf,
    /// Its private key.
    pub private_key: PathBuf,
}

/// What [`make_run_certificates`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunCertificates {
    /// The run's authority's certificate: every machine of the run needs it.
    pub ca_certificate: PathBuf,
    /// The authority's key: it signs certificates for exports added later; keep it off the
    /// collector machines.
    pub ca_key: PathBuf,
    /// The import's pair, then each export's.
    pub pairs: Vec<IssuedPair>,
}

fn make_error(what: &str) -> impl FnOnce(rcgen::Error) -> CertificatesError + '_ {
    move |e| CertificatesError::Make {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

fn write(path: PathBuf, text: &str) -> Result<PathBuf, CertificatesError> {
    std::fs::write(&path, text).map_err(|source| CertificatesError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Writes into `dir` (created if needed) a new authority (`ca.pem`, `ca-key.pem`), the
/// import's certificate naming `import_hosts` (`import.pem`, `import-key.pem`) and one pair
/// for each of `exports` (`NAME.pem`, `NAME-key.pem`). Every certificate is good for
/// serving and for connecting (mutual TLS), with an ECDSA P-256 key. Files are written with
/// the process's umask (sacnav's binaries make them their user's alone). Refuses a folder
/// that holds an authority already.
///
/// # Errors
/// [`CertificatesError`]: an authority there already, no import host, a bad or repeated
/// name, a host that is neither an address nor a DNS name, or a file not written.
pub fn make_run_certificates(
    dir: &Path,
    import_hosts: &[String],
    exports: &[String],
) -> Result<RunCertificates, CertificatesError> {
    if import_hosts.is_empty() {
        return Err(CertificatesError::NoHost);
    }
    let mut names = vec!["import".to_string()];
    for name in exports {
        check_name("export name", name)?;
        if names.contains(name) || name == "ca" {
            return Err(CertificatesError::Duplicate(name.clone()));
        }
        names.push(name.clone());
    }
    let ca_certificate = dir.join("ca.pem");
    if ca_certificate.exists() {
        return Err(CertificatesError::Exists(ca_certificate));
    }
    // Every name checked before anything is written.
    let mut leaf_params = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let sans = if k == 0 {
            import_hosts.to_vec()
        } else {
            vec![name.clone()]
        };
        let params = CertificateParams::new(sans).map_err(|e| CertificatesError::Host {
            host: if k == 0 {
                import_hosts.join(", ")
            } else {
                name.clone()
            },
            reason: e.to_string(),
        })?;
        leaf_params.push(params);
    }
    std::fs::create_dir_all(dir).map_err(|source| CertificatesError::Write {
        path: dir.to_path_buf(),
        source,
    })?;

    let mut ca_params =
        CertificateParams::new(Vec::<String>::new()).map_err(make_error("authority"))?;
    ca_params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca_params
        .distinguished_name
        .push(DnType::CommonName, "sacnav run authority");
    ca_params.key_usages = vec![
        KeyUsagePurpose::KeyCertSign,
        KeyUsagePurpose::CrlSign,
        KeyUsagePurpose::DigitalSignature,
    ];
    let ca_key = KeyPair::generate().map_err(make_error("authority's key"))?;
    let ca_cert = ca_params
        .self_signed(&ca_key)
        .map_err(make_error("authority"))?;
    let ca_key_path = write(dir.join("ca-key.pem"), &ca_key.serialize_pem())?;
    let ca_certificate = write(ca_certificate, &ca_cert.pem())?;
    let issuer = Issuer::new(ca_params, ca_key);

    let mut pairs = Vec::new();
    for (name, mut params) in names.into_iter().zip(leaf_params) {
        params
            .distinguished_name
            .push(DnType::CommonName, name.as_str());
        params.use_authority_key_identifier_extension = true;
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        params.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        let what = format!("certificate of {name}");
        let key = KeyPair::generate().map_err(make_error(&what))?;
        let cert = params.signed_by(&key, &issuer).map_err(make_error(&what))?;
        let private_key = write(dir.join(format!("{name}-key.pem")), &key.serialize_pem())?;
        let certificate = write(dir.join(format!("{name}.pem")), &cert.pem())?;
        pairs.push(IssuedPair {
            name,
            certificate,
            private_key,
        });
    }
    Ok(RunCertificates {
        ca_certificate,
        ca_key: ca_key_path,
        pairs,
    })
}
