//! What the viewer answers when a request cannot be done: an HTTP status and a sentence.

use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// A request the viewer refused or could not carry out. Every one is answered as JSON
/// `{"error": "..."}` with its status, so the page can show the sentence as it is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ApiError {
    /// The request is malformed (an unknown key, a bad rater name, an unknown policy).
    #[error("{0}")]
    BadRequest(String),
    /// What it names does not exist (an episode outside the set, a session that never was).
    #[error("{0}")]
    NotFound(String),
    /// It clashes with what is going on (an episode driven in another tab, one already
    /// finished, a step after the end).
    #[error("{0}")]
    Conflict(String),
    /// The session it names has ended (closed, or idle too long).
    #[error("{0}")]
    Gone(String),
    /// The request names a host other than the viewer's own address (a page elsewhere
    /// reaching it through DNS rebinding), or none.
    #[error("{0}")]
    Forbidden(String),
    /// Keys come faster than the robot is stepped for a person.
    #[error("{0}")]
    TooManyRequests(String),
    /// The viewer failed (a renderer, a checkpoint that would not load, a file it could not
    /// write).
    #[error("{0}")]
    Internal(String),
}

#[derive(Serialize)]
struct ErrorBody<'a> {
    error: &'a str,
}

impl ApiError {
    /// Its HTTP status.
    pub fn status(&self) -> StatusCode {
        match self {
            ApiError::BadRequest(_) => StatusCode::BAD_REQUEST,
            ApiError::NotFound(_) => StatusCode::NOT_FOUND,
            ApiError::Conflict(_) => StatusCode::CONFLICT,
            ApiError::Gone(_) => StatusCode::GONE,
            ApiError::Forbidden(_) => StatusCode::FORBIDDEN,
            ApiError::TooManyRequests(_) => StatusCode::TOO_MANY_REQUESTS,
            ApiError::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    /// An internal error from anything with a cause chain, each cause after a colon.
    pub fn internal(what: &str, error: &(dyn std::error::Error + 'static)) -> Self {
        let mut text = format!("{what}: {error}");
        let mut source = error.source();
        while let Some(e) = source {
            text.push_str(&format!(": {e}"));
            source = e.source();
        }
        ApiError::Internal(text)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status();
        if status.is_server_error() {
            tracing::error!("{self}");
        }
        let text = self.to_string();
        (status, Json(ErrorBody { error: &text })).into_response()
    }
}
