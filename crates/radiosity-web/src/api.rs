//! HTTP routes (docs/viewer.md): the page's files, the JSON API, the GLB and PNG downloads and
//! the WebSocket of frames, behind a Host/Origin check and a body limit.

use crate::assets::{Assets, Refused};
use crate::edits;
use crate::profile;
use crate::session::{Command, Shared};
use axum::body::{Body, Bytes};
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, Query, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode, Uri};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use radiosity::bake;
use radiosity::scene::ToneMapping;
use serde::Deserialize;
use std::sync::Arc;
use tokio::sync::broadcast::error::RecvError;

/// Largest request body.
pub const BODY_LIMIT: usize = 1 << 20;

#[derive(Clone)]
pub struct App {
    pub shared: Arc<Shared>,
    pub assets: Arc<Assets>,
    /// Host header values accepted; empty: any (the server was opened to the network).
    pub hosts: Arc<Vec<String>>,
    /// One image download renders at a time ([`crate::image`]).
    pub rendering: Arc<tokio::sync::Semaphore>,
}

/// The router of the whole server.
pub fn router(app: App) -> Router {
    Router::new()
        .route("/api/scene", get(scene))
        .route("/api/mesh", get(mesh))
        .route("/api/frame", get(frame))
        .route("/api/material", axum::routing::post(material))
        .route("/api/profile", axum::routing::post(profile_put).delete(profile_delete))
        .route("/api/baked.glb", get(baked))
        .route("/api/image.png", get(crate::image::image))
        .route("/api/live", get(live))
        .fallback(asset)
        .layer(middleware::from_fn_with_state(app.clone(), guard))
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .with_state(app)
}

pub(crate) fn error(status: StatusCode, message: impl Into<String>, hint: impl Into<String>) -> Response {
    let body = serde_json::json!({"error": message.into(), "hint": hint.into()}).to_string();
    (status, [(header::CONTENT_TYPE, "application/json")], body).into_response()
}

fn json(body: Arc<str>) -> Response {
    (
        [
            (header::CONTENT_TYPE, "application/json"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        body.to_string(),
    )
        .into_response()
}

/// Refuses requests for another host (DNS rebinding) and WebSocket upgrades from other origins;
/// adds the headers every answer carries.
async fn guard(State(app): State<App>, req: Request, next: Next) -> Response {
    let host = req
        .headers()
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("")
        .to_ascii_lowercase();
    if !app.hosts.is_empty() && !app.hosts.contains(&host) {
        return error(
            StatusCode::FORBIDDEN,
            format!("this server does not answer for host '{host}'"),
            "open the URL the server printed (its address or localhost, with its port)",
        );
    }
    if let Some(origin) = req.headers().get(header::ORIGIN).and_then(|o| o.to_str().ok()) {
        let own = [format!("http://{host}"), format!("https://{host}")];
        let foreign = !own.iter().any(|o| o.eq_ignore_ascii_case(origin));
        // another site's page may link here, but not post edits or open the live socket
        if foreign && (req.method() != Method::GET || req.headers().contains_key(header::UPGRADE)) {
            return error(
                StatusCode::FORBIDDEN,
                format!("requests from origin '{origin}' are refused"),
                "the viewer only talks to its own page",
            );
        }
    }
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert("x-content-type-options", HeaderValue::from_static("nosniff"));
    h.insert("referrer-policy", HeaderValue::from_static("no-referrer"));
    h.insert(
        "content-security-policy",
        HeaderValue::from_static(
            "default-src 'self'; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; \
             connect-src 'self' ws: wss:; frame-ancestors 'none'",
        ),
    );
    res
}

async fn asset(State(app): State<App>, method: Method, uri: Uri) -> Response {
    if method != Method::GET && method != Method::HEAD {
        return error(
            StatusCode::METHOD_NOT_ALLOWED,
            format!("{method} {}", uri.path()),
            "the page's files are GET only",
        );
    }
    let path = uri.path().strip_prefix('/').unwrap_or(uri.path());
    match app.assets.get(path) {
        Ok(a) => {
            let cache = if path.starts_with("assets/") {
                "public, max-age=31536000, immutable"
            } else {
                "no-cache"
            };
            (
                [
                    (header::CONTENT_TYPE, a.mime),
                    (header::CACHE_CONTROL, cache.to_string()),
                ],
                Body::from(a.bytes.into_owned()),
            )
                .into_response()
        }
        Err(Refused::Malformed) => error(
            StatusCode::BAD_REQUEST,
            format!("'{}' is not a path of the page", uri.path()),
            "paths are plain names; nothing outside the page is served",
        ),
        Err(Refused::Missing) => error(StatusCode::NOT_FOUND, format!("no file '{}'", uri.path()), "open /"),
    }
}

async fn scene(State(app): State<App>) -> Response {
    json(app.shared.info.read().expect("info lock").clone())
}

async fn mesh(State(app): State<App>) -> Response {
    json(app.shared.mesh.read().expect("mesh lock").clone())
}

async fn frame(State(app): State<App>) -> Response {
    json(app.shared.frame.read().expect("frame lock").clone())
}

/// The body, if the request says it is JSON.
fn json_body<'a>(headers: &HeaderMap, body: &'a Bytes) -> Result<&'a [u8], Response> {
    let is_json = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json"));
    if !is_json {
        return Err(error(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "the body must be JSON",
            "send Content-Type: application/json",
        ));
    }
    Ok(body)
}

async fn material(State(app): State<App>, headers: HeaderMap, body: Bytes) -> Response {
    let body = match json_body(&headers, &body) {
        Ok(b) => b,
        Err(r) => return r,
    };
    let meta = app.shared.meta.read().expect("meta lock").clone();
    let change = match edits::material(body, &meta.materials, meta.bands) {
        Ok(c) => c,
        Err((m, h)) => return error(StatusCode::BAD_REQUEST, m, h),
    };
    app.shared.send(Command::Material {
        name: change.name,
        reflectance: change.reflectance,
        emission: change.emission,
    });
    json(Arc::from(r#"{"ok":true}"#))
}

async fn profile_put(State(app): State<App>, headers: HeaderMap, body: Bytes) -> Response {
    let body = match json_body(&headers, &body) {
        Ok(b) => b,
        Err(r) => return r,
    };
    let spec = match edits::profile(body) {
        Ok(s) => s,
        Err((m, h)) => return error(StatusCode::BAD_REQUEST, m, h),
    };
    let fitted = {
        let spec = spec.clone();
        match tokio::task::spawn_blocking(move || profile::fit(&spec)).await {
            Ok(Ok(f)) => f,
            Ok(Err((m, h))) => return error(StatusCode::BAD_REQUEST, m, h),
            Err(_) => return error(StatusCode::INTERNAL_SERVER_ERROR, "the fit failed", "try other points"),
        }
    };
    let generation = app.shared.reserve_generation();
    app.shared.send(Command::Profile {
        generation,
        spec: Some(spec),
    });
    let mut v = serde_json::to_value(&fitted).expect("a fit serializes");
    v["generation"] = generation.into();
    json(Arc::from(v.to_string()))
}

async fn profile_delete(State(app): State<App>) -> Response {
    let generation = app.shared.reserve_generation();
    app.shared.send(Command::Profile { generation, spec: None });
    json(Arc::from(
        serde_json::json!({"ok": true, "generation": generation}).to_string(),
    ))
}

#[derive(Deserialize)]
struct BakeQuery {
    exposure: Option<f64>,
    /// The scene format's names: clamp, reinhard, aces.
    tone: Option<ToneMapping>,
}

async fn baked(
    State(app): State<App>,
    q: Result<Query<BakeQuery>, axum::extract::rejection::QueryRejection>,
) -> Response {
    let q = match q {
        Ok(Query(q)) => q,
        Err(e) => {
            return error(
                StatusCode::BAD_REQUEST,
                e.body_text(),
                "use ?exposure=0&tone=clamp (tone: clamp, reinhard or aces)",
            )
        }
    };
    let exposure = q.exposure.unwrap_or(0.0);
    if !exposure.is_finite() || exposure.abs() > 64.0 {
        return error(
            StatusCode::BAD_REQUEST,
            format!("exposure {exposure}"),
            "stops from -64 to 64",
        );
    }
    let tone = q.tone.unwrap_or_default();
    let Some(snap) = app.shared.snapshot.lock().expect("snapshot lock").clone() else {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "no solution yet",
            "wait for the first frame",
        );
    };
    let bytes = tokio::task::spawn_blocking(move || {
        let mesh = bake::baked_values(
            &snap.surfaces,
            &snap.elements,
            &snap.exposed,
            &snap.display,
            exposure,
            tone,
        );
        radiosity::io::export::glb_bytes(&mesh)
    })
    .await
    .unwrap_or_default();
    (
        [
            (header::CONTENT_TYPE, "model/gltf-binary"),
            (
                header::CONTENT_DISPOSITION,
                "attachment; filename=\"radiosity-baked.glb\"",
            ),
        ],
        bytes,
    )
        .into_response()
}

async fn live(State(app): State<App>, ws: WebSocketUpgrade) -> Response {
    ws.max_message_size(64 << 10)
        .on_upgrade(move |socket| client(socket, app.shared))
}

async fn client(mut socket: WebSocket, shared: Arc<Shared>) {
    let mut rx = shared.live.subscribe();
    let first = shared.frame.read().expect("frame lock").clone();
    if first.len() > 2 && socket.send(Message::Text(first.to_string().into())).await.is_err() {
        return;
    }
    loop {
        tokio::select! {
            m = rx.recv() => match m {
                Ok(text) => {
                    if socket.send(Message::Text(text.to_string().into())).await.is_err() {
                        return;
                    }
                }
                // a slow client skips frames: the next one is complete by itself
                Err(RecvError::Lagged(_)) => {}
                Err(RecvError::Closed) => return,
            },
            incoming = socket.recv() => match incoming {
                // the page only listens; pings are answered by axum
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => {}
            },
        }
    }
}
