//! The image download: the current solution rendered from the page's camera by the core's
//! renderer (`radiosity::pipeline::render_values`: the scene's render mode and settings, the
//! direct light per pixel by default), as a PNG. The page's own view interpolates the elements'
//! colours on the GPU; this is the image `radiosity render` would make of the same light.
//!
//! One image is rendered at a time (a second request while one renders is refused with 503,
//! so a held-down button cannot queue minutes of work), and each side is at most
//! [`MAX_SIDE`] pixels.

use crate::api::{error, App};
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use glam::DVec3;
use radiosity::progress::Silent;
use radiosity::scene::{Camera, ToneMapping};
use serde::Deserialize;

/// The largest side of a downloaded image, in pixels.
pub const MAX_SIDE: u32 = 4096;

/// `GET /api/image.png` query: the camera as three comma-separated numbers per point.
#[derive(Deserialize)]
pub struct ImageQuery {
    eye: String,
    look_at: String,
    up: Option<String>,
    /// Vertical field of view, degrees.
    fov: f64,
    width: u32,
    height: u32,
    exposure: Option<f64>,
    tone: Option<ToneMapping>,
}

const HINT: &str = "use ?eye=x,y,z&look_at=x,y,z&up=0,1,0&fov=40&width=800&height=600&exposure=0&tone=clamp";

fn point(name: &str, text: &str) -> Result<DVec3, String> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{name} `{text}` is not three numbers"))?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(DVec3::new(x, y, z)),
        _ => Err(format!("{name} `{text}` is not three finite numbers")),
    }
}

impl ImageQuery {
    /// The camera and the display settings, checked.
    fn parse(&self) -> Result<(Camera, f64, ToneMapping), String> {
        let eye = point("eye", &self.eye)?;
        let look_at = point("look_at", &self.look_at)?;
        let up = match &self.up {
            Some(u) => point("up", u)?,
            None => DVec3::Y,
        };
        if !(self.fov > 0.0 && self.fov < 180.0) {
            return Err(format!("fov {} is not between 0 and 180 degrees", self.fov));
        }
        for (name, side) in [("width", self.width), ("height", self.height)] {
            if side == 0 || side > MAX_SIDE {
                return Err(format!("{name} {side} is not from 1 to {MAX_SIDE} pixels"));
            }
        }
        let exposure = self.exposure.unwrap_or(0.0);
        if !exposure.is_finite() || exposure.abs() > 64.0 {
            return Err(format!("exposure {exposure} is not from -64 to 64 stops"));
        }
        let camera = Camera {
            eye,
            look_at,
            up,
            fov_y_deg: self.fov,
            width: self.width,
            height: self.height,
        };
        Ok((camera, exposure, self.tone.unwrap_or_default()))
    }
}

/// `GET /api/image.png`: the current light rendered from the query's camera.
pub async fn image(
    State(app): State<App>,
    q: Result<Query<ImageQuery>, axum::extract::rejection::QueryRejection>,
) -> Response {
    let q = match q {
        Ok(Query(q)) => q,
        Err(e) => return error(StatusCode::BAD_REQUEST, e.body_text(), HINT),
    };
    let (camera, exposure, tone) = match q.parse() {
        Ok(p) => p,
        Err(message) => return error(StatusCode::BAD_REQUEST, message, HINT),
    };
    let Some(snap) = app.shared.snapshot.lock().expect("snapshot lock").clone() else {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "no solution yet",
            "wait for the first frame",
        );
    };
    let Ok(permit) = app.rendering.clone().try_acquire_owned() else {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "an image is being rendered",
            "wait for it, then ask again",
        );
    };
    let made = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        let mut scene = (*snap.scene).clone();
        scene.camera = camera;
        let image = radiosity::pipeline::render_values(
            &scene,
            &snap.surfaces,
            &snap.elements,
            &snap.exposed,
            &snap.display,
            None,
            &Silent,
        )
        .map_err(|e| e.to_string())?;
        let mut png = Vec::new();
        radiosity::io::write_png(&mut png, &image, exposure, tone).map_err(|e| e.to_string())?;
        Ok::<_, String>(png)
    })
    .await;
    match made {
        Ok(Ok(png)) => (
            [
                (header::CONTENT_TYPE, "image/png"),
                (header::CONTENT_DISPOSITION, "attachment; filename=\"radiosity.png\""),
                (header::CACHE_CONTROL, "no-store"),
            ],
            png,
        )
            .into_response(),
        Ok(Err(message)) => error(StatusCode::BAD_REQUEST, message, "change the camera"),
        Err(_) => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the render failed",
            "try again; the server log has the cause",
        ),
    }
}
