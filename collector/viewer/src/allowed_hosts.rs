//! Which `Host` headers the viewer answers: its own address only.
//!
//! The viewer listens on the loopback address, but a page anywhere on the web can make the
//! browser send requests there through DNS rebinding: a name the page controls first
//! resolves to the page's server, then to 127.0.0.1, and the browser, seeing one origin,
//! lets the page read the answers and post keys. Such a request still carries the page's
//! name in its `Host` header, so the viewer answers only requests whose `Host` is the
//! address it listens on (`127.0.0.1:PORT`, `localhost:PORT`; `[::1]:PORT` when bound there).

use std::net::SocketAddr;

use axum::extract::{Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::api_error::ApiError;

/// The `Host` values the viewer answers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AllowedHosts {
    names: Vec<String>,
}

impl AllowedHosts {
    /// The hosts that name `address`, the socket the viewer listens on: the address itself
    /// and, for a loopback address, `localhost`, each with the port.
    pub fn for_address(address: SocketAddr) -> Self {
        let port = address.port();
        let mut names = vec![address.to_string()];
        if address.ip().is_loopback() {
            names.push(format!("localhost:{port}"));
        }
        Self { names }
    }

    /// Whether a request whose `Host` header reads `host` is answered (names compared
    /// without regard to case, as DNS does).
    pub fn allows(&self, host: &str) -> bool {
        let host = host.trim();
        self.names.iter().any(|n| n.eq_ignore_ascii_case(host))
    }

    /// The hosts, in the order of [`AllowedHosts::for_address`].
    pub fn names(&self) -> &[String] {
        &self.names
    }
}

/// The middleware: a request without a `Host` header, or with one the viewer does not
/// answer, gets 403 and a sentence naming what it may use; any other goes on.
pub async fn check_host(
    State(hosts): State<AllowedHosts>,
    request: Request,
    next: Next,
) -> Response {
    let host = request
        .headers()
        .get(header::HOST)
        .map(|h| h.to_str().unwrap_or("(not text)").to_string());
    match host {
        Some(h) if hosts.allows(&h) => next.run(request).await,
        Some(h) => ApiError::Forbidden(format!(
            "this viewer answers requests for {} only, not for host {h:?}",
            hosts.names().join(" or ")
        ))
        .into_response(),
        None => ApiError::Forbidden(format!(
            "a request must name its host ({})",
            hosts.names().join(" or ")
        ))
        .into_response(),
    }
}
