//! The viewer over HTTP: the page and its JSON requests.

use std::sync::Arc;

use axum::body::Body;
use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Deserialize;

use crate::allowed_hosts::{AllowedHosts, check_host};
use crate::api_error::ApiError;
use crate::key::Key;
use crate::viewer::Viewer;

/// The page: one file, its script and style inline, nothing to build.
pub const PAGE: &str = include_str!("page.html");

/// `POST /api/watch`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WatchRequest {
    /// A policy of `/api/run`'s list.
    pub policy: String,
    /// An episode of the set.
    pub episode: usize,
}

/// `POST /api/play`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlayRequest {
    /// Who drives.
    pub rater: String,
    /// An episode of the raters' set.
    pub episode: usize,
}

/// `POST /api/sessions/{id}/key`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyRequest {
    /// `w`, `a` or `d`.
    pub key: String,
}

type Shared = State<Arc<Viewer>>;

fn body<T>(request: Result<Json<T>, JsonRejection>) -> Result<T, ApiError> {
    request
        .map(|Json(t)| t)
        .map_err(|e| ApiError::BadRequest(e.body_text()))
}

fn session_id(text: &str) -> Result<u64, ApiError> {
    text.parse()
        .map_err(|_| ApiError::BadRequest(format!("session {text:?} is not a session number")))
}

/// The viewer's routes:
///
/// | request | answer |
/// |---|---|
/// | `GET /` | the page |
/// | `GET /api/run` | the run, its episode sets and policies ([`crate::RunInfo`]) |
/// | `GET /api/raters/{rater}` | a rater's finished episodes and report ([`crate::RaterInfo`]) |
/// | `POST /api/watch` `{"policy", "episode"}` | a new session's start ([`crate::EpisodeState`]) |
/// | `POST /api/play` `{"rater", "episode"}` | the same, for a person |
/// | `POST /api/sessions/{id}/step` | the policy's next step |
/// | `POST /api/sessions/{id}/key` `{"key": "w"}` | the person's next step |
/// | `GET /api/sessions/{id}` | where it stands |
/// | `GET /api/sessions/{id}/frame.png` | its current frame |
/// | `DELETE /api/sessions/{id}` | closes it |
///
/// Refusals are `{"error": "..."}` with 400, 403, 404, 409, 410, 429 or 500 ([`ApiError`]); 403
/// answers every request whose `Host` is not among `hosts` ([`check_host`]).
pub fn router(viewer: Arc<Viewer>, hosts: AllowedHosts) -> Router {
    Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route("/api/run", get(|State(v): Shared| async move { Json(v.info()) }))
        .route(
            "/api/raters/{rater}",
            get(|State(v): Shared, Path(rater): Path<String>| async move {
                v.rater(&rater).map(Json)
            }),
        )
        .route(
            "/api/watch",
            post(
                |State(v): Shared, request: Result<Json<WatchRequest>, JsonRejection>| async move {
                    let r = body(request)?;
                    v.watch(&r.policy, r.episode)
                        .await
                        .map(|s| (StatusCode::CREATED, Json(s)))
                },
            ),
        )
        .route(
            "/api/play",
            post(
                |State(v): Shared, request: Result<Json<PlayRequest>, JsonRejection>| async move {
                    let r = body(request)?;
                    v.play(&r.rater, r.episode)
                        .await
                        .map(|s| (StatusCode::CREATED, Json(s)))
                },
            ),
        )
        .route(
            "/api/sessions/{id}/step",
            post(|State(v): Shared, Path(id): Path<String>| async move {
                v.step(session_id(&id)?, None).await.map(Json)
            }),
        )
        .route(
            "/api/sessions/{id}/key",
            post(
                |State(v): Shared,
                 Path(id): Path<String>,
                 request: Result<Json<KeyRequest>, JsonRejection>| async move {
                    let id = session_id(&id)?;
                    let r = body(request)?;
                    let key = Key::from_name(&r.key).ok_or_else(|| {
                        ApiError::BadRequest(format!(
                            "unknown key {:?}: the keys are w (forward), a (turn left) and d \
                             (turn right)",
                            r.key
                        ))
                    })?;
                    v.step(id, Some(key)).await.map(Json)
                },
            ),
        )
        .route(
            "/api/sessions/{id}",
            get(|State(v): Shared, Path(id): Path<String>| async move {
                v.state(session_id(&id)?).await.map(Json)
            })
            .delete(|State(v): Shared, Path(id): Path<String>| async move {
                v.close(session_id(&id)?).map(|()| StatusCode::NO_CONTENT)
            }),
        )
        .route(
            "/api/sessions/{id}/frame.png",
            get(|State(v): Shared, Path(id): Path<String>| async move {
                let png = v.frame(session_id(&id)?).await?;
                Ok::<Response, ApiError>(
                    (
                        [
                            (header::CONTENT_TYPE, "image/png"),
                            (header::CACHE_CONTROL, "no-store"),
                        ],
                        Body::from(png.as_ref().clone()),
                    )
                        .into_response(),
                )
            }),
        )
        .fallback(|uri: axum::http::Uri| async move {
            ApiError::NotFound(format!("nothing at {uri}; the page is at /"))
        })
        .with_state(viewer)
        .layer(axum::middleware::from_fn_with_state(hosts, check_host))
}

/// Serves `viewer` on `listener` until `shutdown` completes; requests in flight are
/// answered first. Only requests whose `Host` names the listener's address are answered
/// ([`AllowedHosts`]).
pub async fn serve(
    listener: tokio::net::TcpListener,
    viewer: Arc<Viewer>,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let hosts = AllowedHosts::for_address(listener.local_addr()?);
    axum::serve(listener, router(viewer, hosts))
        .with_graceful_shutdown(shutdown)
        .await
}
