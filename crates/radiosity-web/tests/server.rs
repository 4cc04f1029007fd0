//! The viewer's server over real sockets: the API, live frames, edits, the file watch, and
//! requests that must be refused (path traversal, foreign hosts and origins, malformed and
//! oversized bodies) without the server going down.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::time::{Duration, Instant};

/// A small closed room with a light: solves in well under a second.
fn room(light: f64) -> String {
    format!(
        r#"version = 1
[camera]
eye = [0.5, 0.5, -1.2]
look_at = [0.5, 0.5, 0.5]
up = [0, 1, 0]
fov = 50
resolution = [64, 64]
[materials]
white = {{ reflectance = 0.7 }}
red = {{ reflectance = [0.6, 0.1, 0.1] }}
lamp = {{ reflectance = 0.5, emission = [{light}, {light}, {light}] }}
[meshing]
element_size = 0.25
[[objects]]
name = "room"
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
inward = true
material = "white"
[[objects]]
name = "lamp"
type = "polygon"
material = "lamp"
vertices = [[0.6, 0.99, 0.4], [0.6, 0.99, 0.6], [0.4, 0.99, 0.6], [0.4, 0.99, 0.4]]
[[objects]]
name = "wall"
type = "polygon"
material = "red"
vertices = [[0.99, 0, 0], [0.99, 0, 1], [0.99, 1, 1], [0.99, 1, 0]]
"#
    )
}

struct Fixture {
    _dir: tempfile::TempDir,
    path: std::path::PathBuf,
    server: Option<radiosity_web::Server>,
}

impl Fixture {
    fn new(watch: bool) -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("room.toml");
        std::fs::write(&path, room(10.0)).unwrap();
        let server = radiosity_web::start(radiosity_web::Options {
            scene: path.clone(),
            port: 0,
            watch,
            ..Default::default()
        })
        .unwrap();
        Fixture {
            _dir: dir,
            path,
            server: Some(server),
        }
    }
    fn addr(&self) -> SocketAddr {
        self.server.as_ref().unwrap().addr
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            s.stop().unwrap();
        }
    }
}

/// Sends raw bytes and returns (status, headers + body as text). Status 0: the connection was
/// closed without an answer.
fn raw(addr: SocketAddr, request: &[u8]) -> (u16, String) {
    raw_within(addr, request, Duration::from_secs(20))
}

/// [`raw`] that gives up reading after `wait` (for requests the server may leave hanging).
fn raw_within(addr: SocketAddr, request: &[u8], wait: Duration) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(wait)).unwrap();
    let _ = s.write_all(request);
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let text = String::from_utf8_lossy(&out).into_owned();
    let status = text.split_whitespace().nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    (status, text)
}

fn get(addr: SocketAddr, path: &str) -> (u16, String) {
    raw(
        addr,
        format!(
            "GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\r\n",
            addr.port()
        )
        .as_bytes(),
    )
}

/// A GET whose body is bytes: the head as text and the body.
fn download(addr: SocketAddr, path: &str) -> (String, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\r\n",
        addr.port()
    )
    .unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).unwrap();
    let split = out.windows(4).position(|w| w == b"\r\n\r\n").unwrap() + 4;
    (
        String::from_utf8_lossy(&out[..split]).into_owned(),
        out[split..].to_vec(),
    )
}

fn post(addr: SocketAddr, path: &str, body: &str) -> (u16, String) {
    raw(
        addr,
        format!(
            "POST {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            addr.port(),
            body.len()
        )
        .as_bytes(),
    )
}

fn body_json(text: &str) -> serde_json::Value {
    let body = text.split_once("\r\n\r\n").map(|(_, b)| b).unwrap_or("");
    serde_json::from_str(body).unwrap_or_else(|e| panic!("not JSON ({e}): {body:.200}"))
}

/// Polls /api/frame until `done` holds (or fails after 60 s).
fn wait_frame(addr: SocketAddr, done: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
    let t = Instant::now();
    loop {
        let (status, text) = get(addr, "/api/frame");
        assert_eq!(status, 200);
        let f = body_json(&text);
        if f.get("type").is_some() && done(&f) {
            return f;
        }
        assert!(t.elapsed() < Duration::from_secs(60), "no such frame: {:.300}", text);
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn wait_scene(addr: SocketAddr, done: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
    let t = Instant::now();
    loop {
        let s = body_json(&get(addr, "/api/scene").1);
        if done(&s) {
            return s;
        }
        assert!(t.elapsed() < Duration::from_secs(60), "no such scene: {s}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn luminance_sum(f: &serde_json::Value) -> f64 {
    f["radiance"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .sum()
}

#[test]
fn the_scene_the_mesh_and_converged_frames() {
    let fx = Fixture::new(false);
    let a = fx.addr();
    let scene = wait_scene(a, |s| s["generation"].as_u64() == Some(1));
    assert_eq!(scene["bands"], 3);
    assert_eq!(scene["camera"]["width"], 64);
    assert!(scene["elements"].as_u64().unwrap() > 50);
    let names: Vec<&str> = scene["materials"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"red") && names.contains(&"lamp"), "{names:?}");
    let mesh = body_json(&get(a, "/api/mesh").1);
    let vertices = mesh["positions"].as_array().unwrap().len() / 3;
    let indices = mesh["indices"].as_array().unwrap();
    assert!(vertices > 0 && indices.len().is_multiple_of(3));
    assert!(indices.iter().all(|i| (i.as_u64().unwrap() as usize) < vertices));
    assert!(!mesh["wire"].as_array().unwrap().is_empty());
    let f = wait_frame(a, |f| f["converged"] == true);
    assert_eq!(f["generation"], 1);
    assert_eq!(f["radiance"].as_array().unwrap().len(), 3 * vertices);
    assert!(f["unshot"].as_f64().unwrap() < 1e-5 * 1.0001);
    // the lamp's radiance is E/π = 10/π; the brightest vertex is at least that
    let max = f["radiance"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(max >= 10.0 / std::f64::consts::PI * 0.999, "max radiance {max}");
}

#[test]
fn a_material_edit_re_solves_from_the_current_solution() {
    let fx = Fixture::new(false);
    let a = fx.addr();
    let before = wait_frame(a, |f| f["converged"] == true);
    let (status, text) = post(a, "/api/material", r#"{"name": "lamp", "emission": 20}"#);
    assert_eq!(status, 200, "{text}");
    // twice the light: every radiance doubles (the system is linear in E)
    let after = wait_frame(a, |f| {
        f["converged"] == true && (luminance_sum(f) > 1.5 * luminance_sum(&before))
    });
    let ratio = luminance_sum(&after) / luminance_sum(&before);
    assert!((ratio - 2.0).abs() < 1e-3, "ratio {ratio}");
    let scene = body_json(&get(a, "/api/scene").1);
    let lamp = scene["materials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "lamp")
        .unwrap();
    assert_eq!(lamp["emission"][0], 20.0);
    // the mesh did not change
    assert_eq!(scene["generation"], 1);
}

#[test]
fn the_profile_surface_is_fitted_and_added_then_removed() {
    let fx = Fixture::new(false);
    let a = fx.addr();
    wait_frame(a, |f| f["converged"] == true);
    let elements = body_json(&get(a, "/api/scene").1)["elements"].as_u64().unwrap();
    let body =
        r#"{"kind": "revolution", "points": [[0,0],[0.5,0.02],[0.6,0.2],[0.35,0.5],[0.3,0.7],[0.45,0.95],[0,0.96]]}"#;
    let (status, text) = post(a, "/api/profile", body);
    assert_eq!(status, 200, "{text}");
    let fit = body_json(&text);
    assert_eq!(fit["curve"].as_array().unwrap().len(), 200);
    assert!(fit["rms"].as_f64().unwrap() < 0.05);
    let g = fit["generation"].as_u64().unwrap();
    let scene = wait_scene(a, |s| s["generation"].as_u64().unwrap() >= g);
    assert!(scene["error"].is_null(), "{scene}");
    assert!(scene["elements"].as_u64().unwrap() > elements, "{scene}");
    assert_eq!(scene["profile"]["kind"], "revolution");
    let f = wait_frame(a, |f| f["converged"] == true && f["generation"].as_u64() == Some(g));
    let mesh = body_json(&get(a, "/api/mesh").1);
    assert_eq!(
        f["radiance"].as_array().unwrap().len(),
        mesh["positions"].as_array().unwrap().len()
    );
    let (status, text) = raw(
        a,
        format!(
            "DELETE /api/profile HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\r\n",
            a.port()
        )
        .as_bytes(),
    );
    assert_eq!(status, 200, "{text}");
    let g2 = body_json(&text)["generation"].as_u64().unwrap();
    let scene = wait_scene(a, |s| s["generation"].as_u64().unwrap() >= g2);
    assert_eq!(scene["elements"].as_u64().unwrap(), elements);
    assert!(scene["profile"].is_null());
}

#[test]
fn the_baked_download_is_a_glb_of_the_current_light() {
    let fx = Fixture::new(false);
    let a = fx.addr();
    wait_frame(a, |f| f["converged"] == true);
    let (head, glb) = download(a, "/api/baked.glb?exposure=1&tone=reinhard");
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    assert!(head.contains("model/gltf-binary"));
    let glb = &glb[..];
    assert_eq!(&glb[..4], b"glTF");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("baked.glb");
    std::fs::write(&p, glb).unwrap();
    let model = radiosity::io::model::read_model(&p).unwrap();
    let triangles: usize = model.parts.iter().map(|m| m.mesh.triangles.len()).sum();
    assert!(triangles > 100, "{triangles} triangles");
    assert_eq!(get(a, "/api/baked.glb?tone=sepia").0, 400);
    assert_eq!(get(a, "/api/baked.glb?exposure=nan").0, 400);
}

/// The image download is the core's render of the current light from the asked camera: a lit
/// PNG of the asked size; bad cameras, sizes, exposures and tone curves are refused with 400
/// and a hint.
#[test]
fn the_image_download_is_the_renderers_image_from_the_pages_camera() {
    let fx = Fixture::new(false);
    let a = fx.addr();
    wait_frame(a, |f| f["converged"] == true);
    // a camera inside the room (the scene's own looks at the back of the near wall)
    let query = "eye=0.5,0.5,0.05&look_at=0.5,0.5,1&up=0,1,0&fov=80&width=48&height=32&exposure=0&tone=clamp";
    let (head, body) = download(a, &format!("/api/image.png?{query}"));
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    assert!(head.contains("image/png"), "{head}");
    let png = image::load_from_memory(&body).unwrap().to_rgb8();
    assert_eq!((png.width(), png.height()), (48, 32));
    // lit: the room is not black
    let mean: f64 = png
        .pixels()
        .map(|p| p.0.iter().map(|&c| c as f64).sum::<f64>())
        .sum::<f64>()
        / (48.0 * 32.0 * 3.0);
    assert!(mean > 5.0, "mean pixel {mean}");
    for bad in [
        "eye=0,0&look_at=0,0,1&fov=40&width=8&height=8",
        "eye=0,0,0&look_at=0,0,1&fov=180&width=8&height=8",
        "eye=0,0,0&look_at=0,0,1&fov=40&width=0&height=8",
        "eye=0,0,0&look_at=0,0,1&fov=40&width=5000&height=8",
        "eye=0,0,0&look_at=0,0,0&fov=40&width=8&height=8",
        "eye=nan,0,0&look_at=0,0,1&fov=40&width=8&height=8",
        "eye=0,0,0&look_at=0,0,1&fov=40&width=8&height=8&exposure=99",
        "eye=0,0,0&look_at=0,0,1&fov=40&width=8&height=8&tone=sepia",
    ] {
        let (status, text) = get(a, &format!("/api/image.png?{bad}"));
        assert_eq!(status, 400, "{bad}: {text}");
        assert!(
            body_json(&text)["hint"].as_str().is_some_and(|h| !h.is_empty()),
            "{bad}: {text}"
        );
    }
}

#[test]
fn no_path_reaches_outside_the_page() {
    let fx = Fixture::new(false);
    let a = fx.addr();
    for path in [
        "/../Cargo.toml",
        "/assets/../../Cargo.toml",
        "/%2e%2e/%2e%2e/Cargo.toml",
        "/assets/..%2f..%2fCargo.toml",
        "/assets/%2e%2e%5c%2e%2e%5cCargo.toml",
        "/..\\..\\Cargo.toml",
        "/.git/config",
        "/assets/.env",
        "/PLACEHOLDER",
        "//etc/passwd",
        "/index.html%00.js",
        "/etc/passwd",
    ] {
        let (status, text) = get(a, path);
        assert!(status == 400 || status == 404, "{path}: {status}\n{text:.300}");
        assert!(
            !text.contains("[workspace]") && !text.contains("root:"),
            "{path} leaked a file"
        );
    }
    let (status, text) = get(a, "/");
    assert_eq!(status, 200, "{text:.300}");
    assert!(text.to_ascii_lowercase().contains("<!doctype html>"));
    assert!(text.contains("x-content-type-options: nosniff"));
}

#[test]
fn bad_requests_are_refused_and_the_server_goes_on() {
    let fx = Fixture::new(false);
    let a = fx.addr();
    let port = a.port();
    // foreign Host (DNS rebinding), foreign Origin on an edit and on the live socket
    let (s, text) = raw(
        a,
        b"GET /api/scene HTTP/1.1\r\nHost: attacker.example\r\nConnection: close\r\n\r\n",
    );
    assert_eq!(s, 403, "{text}");
    let body = r#"{"name":"red","reflectance":0.1}"#;
    let (s, _) = raw(
        a,
        format!(
            "POST /api/material HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nOrigin: http://attacker.example\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        )
        .as_bytes(),
    );
    assert_eq!(s, 403);
    let (s, _) = raw_within(
        a,
        format!(
            "GET /api/live HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nOrigin: http://attacker.example\r\nConnection: Upgrade\r\nUpgrade: websocket\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"
        )
        .as_bytes(),
        Duration::from_secs(3),
    );
    assert_eq!(s, 403);
    // malformed and wrong bodies
    let cases: Vec<(&str, &str, u16, &str)> = vec![
        (
            "/api/material",
            r#"{"name": "red", "reflectance": [0.1,"#,
            400,
            "line 1, column",
        ),
        ("/api/material", r#"{"name": "marble", "reflectance": 0.5}"#, 400, "red"),
        (
            "/api/material",
            r#"{"name": "red", "reflectance": 1.5}"#,
            400,
            "below 1",
        ),
        (
            "/api/material",
            r#"{"name": "red", "reflectance": [0.1, 0.2]}"#,
            400,
            "3 bands",
        ),
        ("/api/material", r#"{"name": "red", "emission": -1}"#, 400, "0 or more"),
        (
            "/api/material",
            r#"{"name": "red", "reflectance": 1e999}"#,
            400,
            "malformed",
        ),
        ("/api/material", r#"{"name": "red"}"#, 400, "nothing to change"),
        ("/api/material", r#"{"name": "red", "colour": 1}"#, 400, "unknown field"),
        ("/api/material", r#"[]"#, 400, "malformed"),
        (
            "/api/profile",
            r#"{"kind": "revolution", "points": [[0,0],[1,1],[0.5,0.5]]}"#,
            400,
            "3 points",
        ),
        (
            "/api/profile",
            r#"{"kind": "loft", "points": []}"#,
            400,
            "unknown variant",
        ),
        (
            "/api/profile",
            r#"{"kind": "sweep", "points": [[0,0],[9,1],[0.5,0.5],[0.1,0.1],[0.2,0.3]]}"#,
            400,
            "outside",
        ),
    ];
    for (path, body, want, says) in &cases {
        let (s, text) = post(a, path, body);
        assert_eq!(s, *want, "{path} {body}: {text}");
        assert!(text.contains(says), "{path} {body}: wanted '{says}' in {text}");
    }
    let many: Vec<String> = (0..300).map(|k| format!("[{}, 0.5]", k as f64 / 300.0)).collect();
    let (s, text) = post(
        a,
        "/api/profile",
        &format!(r#"{{"kind": "sweep", "points": [{}]}}"#, many.join(",")),
    );
    assert_eq!(s, 400, "{text}");
    // not JSON at all
    let (s, _) = raw(
        a,
        format!("POST /api/material HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: text/plain\r\nContent-Length: 2\r\nConnection: close\r\n\r\nhi").as_bytes(),
    );
    assert_eq!(s, 415);
    // over the body limit
    let big = format!(r#"{{"name": "{}", "reflectance": 0.5}}"#, "x".repeat(2 << 20));
    let (s, _) = raw_within(
        a,
        format!(
            "POST /api/material HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{big}",
            big.len()
        )
        .as_bytes(),
        Duration::from_secs(3),
    );
    assert!(s == 413 || s == 0, "status {s}");
    // wrong method, garbage, a request line that never ends
    let (s, _) = raw(
        a,
        format!("PUT /index.html HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n").as_bytes(),
    );
    assert_eq!(s, 405);
    let (s, _) = raw_within(
        a,
        b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03garbage\r\n\r\n",
        Duration::from_secs(3),
    );
    assert!(s == 400 || s == 0, "status {s}");
    let (s, _) = raw_within(
        a,
        format!("GET /{} HTTP/1.1\r\n", "a".repeat(100_000)).as_bytes(),
        Duration::from_secs(3),
    );
    assert!(s == 400 || s == 414 || s == 431 || s == 0, "status {s}");
    // and it still answers
    assert_eq!(get(a, "/api/scene").0, 200);
    wait_frame(a, |f| f["converged"] == true);
}

#[test]
fn saving_the_scene_file_reloads_it_and_a_broken_file_keeps_the_last_good_scene() {
    let fx = Fixture::new(true);
    let a = fx.addr();
    wait_frame(a, |f| f["converged"] == true && f["generation"] == 1);
    std::fs::write(&fx.path, room(30.0)).unwrap();
    let scene = wait_scene(a, |s| s["generation"].as_u64().unwrap() >= 2);
    let lamp = scene["materials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "lamp")
        .unwrap()
        .clone();
    assert_eq!(lamp["emission"][0], 30.0);
    let g = scene["generation"].as_u64().unwrap();
    wait_frame(a, |f| f["converged"] == true && f["generation"].as_u64() == Some(g));
    std::fs::write(&fx.path, room(30.0).replace("fov = 50", "fov = \"wide\"")).unwrap();
    let scene = wait_scene(a, |s| !s["error"].is_null());
    let message = scene["error"]["message"].as_str().unwrap();
    assert!(message.contains("room.toml:") && message.contains("fov"), "{message}");
    assert_eq!(scene["generation"].as_u64().unwrap(), g, "the last good scene stays");
    assert_eq!(get(a, "/api/frame").0, 200);
    // an expression of 100,000 nested parentheses: a located error, the server goes on
    let n = 100_000;
    let deep = format!(
        "{}[[objects]]\ntype = \"heightfield\"\nmaterial = \"white\"\nz = \"{}x{}\"\nx_range = [0, 1]\ny_range = [0, 1]\n",
        room(30.0),
        "(".repeat(n),
        ")".repeat(n)
    );
    std::fs::write(&fx.path, deep).unwrap();
    let scene = wait_scene(a, |s| {
        s["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("levels deep"))
    });
    let message = scene["error"]["message"].as_str().unwrap();
    assert!(message.contains("room.toml:"), "{message}");
    assert_eq!(scene["generation"].as_u64().unwrap(), g, "the last good scene stays");
    assert_eq!(get(a, "/api/frame").0, 200);
}

#[test]
fn a_saved_scene_that_cannot_fit_keeps_the_last_good_scene() {
    // a sphere at tessellation tolerance 1e-9 asks for a grid of billions of points: refused
    // before it allocates, with the figure, and the viewer goes on with the last good scene
    let fx = Fixture::new(true);
    let a = fx.addr();
    wait_frame(a, |f| f["converged"] == true && f["generation"] == 1);
    let ball = "[[objects]]\nname = \"ball\"\ntype = \"sphere\"\nradius = 0.1\nmaterial = \"white\"\n\
                transform = { translate = [0.5, 0.3, 0.5] }\n";
    let text = room(30.0).replace("element_size = 0.25", "element_size = 0.25\ntolerance = 1e-9") + ball;
    std::fs::write(&fx.path, text).unwrap();
    let scene = wait_scene(a, |s| !s["error"].is_null());
    let message = scene["error"]["message"].as_str().unwrap();
    assert!(message.contains("ball") && message.contains("grid of"), "{message}");
    assert_eq!(scene["generation"].as_u64().unwrap(), 1, "the last good scene stays");
    assert_eq!(get(a, "/api/frame").0, 200);
}

#[test]
fn the_live_socket_sends_the_latest_frame_first() {
    use futures_util::StreamExt;
    let fx = Fixture::new(false);
    let a = fx.addr();
    wait_frame(a, |f| f["converged"] == true);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://127.0.0.1:{}/api/live", a.port()))
            .await
            .unwrap();
        let m = tokio::time::timeout(Duration::from_secs(20), ws.next())
            .await
            .unwrap()
            .unwrap()
            .unwrap();
        let v: serde_json::Value = serde_json::from_str(m.to_text().unwrap()).unwrap();
        assert_eq!(v["type"], "frame");
        assert_eq!(v["converged"], true);
    });
}

#[test]
fn a_bad_scene_or_a_network_address_fails_before_serving() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, "version = 1\n[camera]\neye = [0, 0\n").unwrap();
    let e = radiosity_web::start(radiosity_web::Options {
        scene: p,
        port: 0,
        watch: false,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("bad.toml:"), "{e}");
    let e = radiosity_web::start(radiosity_web::Options {
        scene: Path::new("missing.toml").to_path_buf(),
        port: 0,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("missing.toml"), "{e}");
    let good = dir.path().join("room.toml");
    std::fs::write(&good, room(1.0)).unwrap();
    let e = radiosity_web::start(radiosity_web::Options {
        scene: good,
        host: "0.0.0.0".parse().unwrap(),
        port: 0,
        watch: false,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("--open-to-network"), "{e}");
}

#[test]
fn any_loopback_address_serves_the_url_it_prints() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("room.toml");
    std::fs::write(&path, room(1.0)).unwrap();
    let server = radiosity_web::start(radiosity_web::Options {
        scene: path,
        host: "127.0.0.2".parse().unwrap(),
        port: 0,
        watch: false,
        ..Default::default()
    })
    .unwrap();
    let a = server.addr;
    let url = server.url();
    let host = url.trim_start_matches("http://").trim_end_matches('/');
    assert_eq!(host, format!("127.0.0.2:{}", a.port()));
    let request = |host: &str| {
        format!("GET /api/scene HTTP/1.1\r\nHost: {host}\r\nOrigin: http://{host}\r\nConnection: close\r\n\r\n")
    };
    let (s, text) = raw(a, request(host).as_bytes());
    assert_eq!(s, 200, "{text}");
    let (s, text) = raw(a, request(&format!("localhost:{}", a.port())).as_bytes());
    assert_eq!(s, 200, "{text}");
    let (s, _) = raw(a, request(&format!("127.0.0.3:{}", a.port())).as_bytes());
    assert_eq!(s, 403, "another address than the one served is refused");
    server.stop().unwrap();
}

#[test]
fn adaptive_levels_refine_the_mesh_as_a_new_generation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("room.toml");
    let text = room(10.0).replace("element_size = 0.25", "element_size = 0.25\nadaptive_levels = 1");
    std::fs::write(&path, text).unwrap();
    // the scene's own elements (generation 1 may be refined before a poll sees it)
    let scene = radiosity::scene::load(&path).unwrap();
    let surfaces = radiosity::pipeline::surfaces(&scene).unwrap();
    let first = radiosity::pipeline::elements(&scene, &surfaces).unwrap().len() as u64;
    let server = radiosity_web::start(radiosity_web::Options {
        scene: path,
        port: 0,
        watch: false,
        ..Default::default()
    })
    .unwrap();
    let a = server.addr;
    // the first solve's level, then the refined elements solved from it
    let f = wait_frame(a, |f| f["converged"] == true && f["generation"] == 2);
    let scene = wait_scene(a, |s| s["generation"].as_u64() == Some(2));
    let refined = scene["elements"].as_u64().unwrap();
    assert!(refined > first, "{first} → {refined} elements");
    let mesh = body_json(&get(a, "/api/mesh").1);
    assert_eq!(mesh["generation"], 2);
    assert_eq!(
        f["radiance"].as_array().unwrap().len(),
        mesh["positions"].as_array().unwrap().len()
    );
    server.stop().unwrap();
}
