//! TLS for both listeners (`--tls-cert`, `--tls-key`: PEM files): rustls with the `ring`
//! provider, TLS 1.2 and 1.3. ALPN offers `h2` and `http/1.1` on the HTTP listener and `h2`
//! only on the gRPC one.

use rustls_pki_types::pem::PemObject;
use rustls_pki_types::{CertificateDer, PrivateKeyDer};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use tokio_rustls::rustls;
use tokio_rustls::TlsAcceptor;

/// The certificate chain and key files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    /// PEM certificate chain (leaf first).
    pub cert: PathBuf,
    /// PEM private key (PKCS#8, PKCS#1 or SEC1).
    pub key: PathBuf,
}

/// The acceptors of both listeners.
#[derive(Clone)]
pub struct TlsAcceptors {
    /// HTTP: ALPN `h2`, `http/1.1`.
    pub http: TlsAcceptor,
    /// gRPC: ALPN `h2`.
    pub grpc: TlsAcceptor,
}

fn read_err(path: &Path, what: &str, e: impl std::fmt::Display) -> String {
    format!("cannot read the TLS {what} {}: {e}", path.display())
}

/// Loads the files and builds the acceptors.
pub fn acceptors(files: &TlsFiles) -> Result<TlsAcceptors, String> {
    let certs: Vec<CertificateDer<'static>> = CertificateDer::pem_file_iter(&files.cert)
        .map_err(|e| read_err(&files.cert, "certificate", e))?
        .collect::<Result<_, _>>()
        .map_err(|e| read_err(&files.cert, "certificate", e))?;
    if certs.is_empty() {
        return Err(read_err(&files.cert, "certificate", "no CERTIFICATE in it"));
    }
    let key =
        PrivateKeyDer::from_pem_file(&files.key).map_err(|e| read_err(&files.key, "key", e))?;
    let config = |alpn: &[&[u8]]| -> Result<TlsAcceptor, String> {
        // ring builds without cmake or NASM; rustls deprecates it only for lacking the
        // post-quantum key exchange (aws-lc-rs has it).
        #[allow(deprecated)]
        let provider = Arc::new(rustls::crypto::ring::default_provider());
        let mut c = rustls::ServerConfig::builder_with_provider(provider)
            .with_safe_default_protocol_versions()
            .map_err(|e| format!("TLS: {e}"))?
            .with_no_client_auth()
            .with_single_cert(certs.clone(), key.clone_key())
            .map_err(|e| format!("TLS certificate and key: {e}"))?;
        c.alpn_protocols = alpn.iter().map(|p| p.to_vec()).collect();
        Ok(TlsAcceptor::from(Arc::new(c)))
    };
    Ok(TlsAcceptors {
        http: config(&[b"h2", b"http/1.1"])?,
        grpc: config(&[b"h2"])?,
    })
}
