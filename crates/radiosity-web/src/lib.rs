//! `radiosity serve`: the live viewer. A local HTTP server over the core library, with a
//! WebSocket of intermediate solutions while progressive shooting converges, edits of materials
//! and of a profile surface that re-solve from the current solution, and a watch on the scene
//! file. The page (web/: TypeScript, three.js, Vite) is compiled into this crate by build.rs.
//!
//! The protocol is in docs/viewer.md. This crate is a face over the core like the CLI and the
//! Python package: the core has no HTTP in it.

pub mod api;
pub mod assets;
pub mod edits;
pub mod image;
pub mod profile;
pub mod session;

use radiosity::scene::Scene;
use radiosity::Error;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;

/// How to serve.
#[derive(Debug, Clone)]
pub struct Options {
    /// The scene file (.toml) or model (.obj, .gltf, .glb, .ply, .stl).
    pub scene: PathBuf,
    pub host: IpAddr,
    /// 0: any free port.
    pub port: u16,
    /// Shooting stops when the unshot power is this fraction of the emitted power.
    pub tolerance: f64,
    /// Reload when the scene file changes.
    pub watch: bool,
    /// Allow a host that is not loopback (the server has no authentication).
    pub open_to_network: bool,
    /// Where the files that models name may be (the model's folder by default).
    pub files: radiosity::io::model::ReferencedFiles,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            scene: PathBuf::new(),
            host: IpAddr::V4(Ipv4Addr::LOCALHOST),
            port: 8080,
            tolerance: 1e-5,
            watch: true,
            open_to_network: false,
            files: Default::default(),
        }
    }
}

/// A running server.
pub struct Server {
    pub addr: SocketAddr,
    /// Notes for the user (a placeholder page, the network warning).
    pub notes: Vec<String>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<Result<(), Error>>>,
    shared: Arc<session::Shared>,
    worker: Option<std::thread::JoinHandle<()>>,
    _watcher: Option<notify::RecommendedWatcher>,
}

impl Server {
    /// The page's URL.
    pub fn url(&self) -> String {
        match self.addr {
            SocketAddr::V6(a) => format!("http://[{}]:{}/", a.ip(), a.port()),
            SocketAddr::V4(a) => format!("http://{}:{}/", a.ip(), a.port()),
        }
    }

    /// A handle that stops the server from another thread (a Ctrl-C handler).
    pub fn stopper(&mut self) -> Stopper {
        Stopper(Arc::new(std::sync::Mutex::new(self.stop.take())))
    }

    /// Waits until the server stops (see [`Server::stopper`]).
    pub fn wait(mut self) -> Result<(), Error> {
        let r = self.thread.take().map(|t| t.join().unwrap_or(Ok(()))).unwrap_or(Ok(()));
        self.shutdown_worker();
        r
    }

    /// Stops the server and waits for it.
    pub fn stop(mut self) -> Result<(), Error> {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        self.shutdown_worker();
        self.thread.take().map(|t| t.join().unwrap_or(Ok(()))).unwrap_or(Ok(()))
    }

    fn shutdown_worker(&mut self) {
        self.shared.send(session::Command::Shutdown);
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        self.shared.send(session::Command::Shutdown);
    }
}

/// Stops a [`Server`].
#[derive(Clone)]
pub struct Stopper(Arc<std::sync::Mutex<Option<tokio::sync::oneshot::Sender<()>>>>);

impl Stopper {
    pub fn stop(&self) {
        if let Some(s) = self.0.lock().expect("stopper lock").take() {
            let _ = s.send(());
        }
    }
}

fn invalid(message: String, hint: &str) -> Error {
    Error::Invalid {
        message,
        hint: hint.into(),
    }
}

/// Loads the scene (its errors are the caller's, before anything listens), binds, and serves
/// on a thread of its own; returns once the port is bound.
pub fn start(options: Options) -> Result<Server, Error> {
    if !(options.tolerance > 0.0 && options.tolerance < 1.0) {
        return Err(invalid(
            format!("tolerance {} is not between 0 and 1", options.tolerance),
            "the unshot fraction of the emitted power at which shooting stops, say 1e-5",
        ));
    }
    if !options.host.is_loopback() && !options.open_to_network {
        return Err(invalid(
            format!("{} is not a loopback address", options.host),
            "the viewer has no authentication: add --open-to-network to serve other machines anyway",
        ));
    }
    let (scene, _notes): (Scene, _) = radiosity::scene::load_scene_or_model_with(&options.scene, options.files)?;
    // what the worker will build: fail now, with the file's error, rather than in the page
    radiosity::pipeline::surfaces(&scene)?;
    let assets = assets::Assets::from_env();
    let mut notes = Vec::new();
    if assets.is_placeholder() {
        notes.push(
            "this binary was built without the viewer page (no Node.js at build time): the page says how to build it"
                .to_string(),
        );
    }
    if !options.host.is_loopback() {
        notes.push(format!(
            "serving on {} to the network, without authentication",
            options.host
        ));
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .thread_name("radiosity-http")
        .build()
        .map_err(|e| {
            invalid(
                format!("cannot start the server's runtime: {e}"),
                "check the system's thread limits",
            )
        })?;
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind(SocketAddr::new(
            options.host,
            options.port,
        )))
        .map_err(|e| {
            invalid(
                format!("cannot listen on {}:{}: {e}", options.host, options.port),
                "choose another --port (0 picks a free one)",
            )
        })?;
    let addr = listener
        .local_addr()
        .map_err(|e| invalid(format!("no local address: {e}"), "try again"))?;
    let (shared, worker) = session::start(
        scene,
        session::SessionOptions {
            path: options.scene.clone(),
            tolerance: options.tolerance,
            files: options.files,
        },
    );
    let watcher = if options.watch {
        Some(watch(&options.scene, shared.clone())?)
    } else {
        None
    };
    let hosts = if options.host.is_loopback() {
        // the printed URL's own host (any of 127/8 or ::1), and the usual names of loopback
        let p = addr.port();
        let mut hosts = vec![addr.to_string(), format!("localhost:{p}")];
        for h in [format!("127.0.0.1:{p}"), format!("[::1]:{p}")] {
            if !hosts.contains(&h) {
                hosts.push(h);
            }
        }
        hosts
    } else {
        Vec::new()
    };
    let app = api::App {
        shared: shared.clone(),
        assets: Arc::new(assets),
        hosts: Arc::new(hosts),
        rendering: Arc::new(tokio::sync::Semaphore::new(1)),
    };
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let thread = std::thread::Builder::new()
        .name("radiosity-serve".into())
        .spawn(move || {
            runtime.block_on(async move {
                axum::serve(listener, api::router(app))
                    .with_graceful_shutdown(async {
                        let _ = stop_rx.await;
                    })
                    .await
                    .map_err(|e| invalid(format!("the server failed: {e}"), "restart it"))
            })
        })
        .map_err(|e| {
            invalid(
                format!("cannot start the server thread: {e}"),
                "check the system's thread limits",
            )
        })?;
    Ok(Server {
        addr,
        notes,
        stop: Some(stop_tx),
        thread: Some(thread),
        shared,
        worker: Some(worker),
        _watcher: watcher,
    })
}

/// Watches the scene file's folder (editors save by writing a new file and renaming it) and
/// queues a reload when the file changes.
fn watch(path: &std::path::Path, shared: Arc<session::Shared>) -> Result<notify::RecommendedWatcher, Error> {
    use notify::{EventKind, RecursiveMode, Watcher};
    let file = std::fs::canonicalize(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: format!("cannot resolve the scene's path: {e}"),
        source: Some(e),
    })?;
    let dir = file
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_else(|| PathBuf::from("."));
    let name = file.file_name().map(|n| n.to_os_string());
    let mut watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
        let Ok(event) = event else { return };
        let ours = event
            .paths
            .iter()
            .any(|p| p.file_name().map(|n| n.to_os_string()) == name);
        if ours && matches!(event.kind, EventKind::Modify(_) | EventKind::Create(_)) {
            let generation = shared.reserve_generation();
            shared.send(session::Command::Reload { generation });
        }
    })
    .map_err(|e| invalid(format!("cannot watch the scene file: {e}"), "pass --no-watch"))?;
    watcher
        .watch(&dir, RecursiveMode::NonRecursive)
        .map_err(|e| invalid(format!("cannot watch {}: {e}", dir.display()), "pass --no-watch"))?;
    Ok(watcher)
}
